"""Subcommands of `treehop-gcs`: each module here defines `register(subparsers)`.

A module registers its subparser and sets `run=<callable(args) -> int>` as its default; `gcs.cli`
discovers the modules, so adding a subcommand is adding a file.
"""
