"""`treehop-gcs`: the ground station's command line."""

import os

os.environ.setdefault("MAVLINK20", "1")  # before anything imports pymavlink

import argparse
import importlib
import pkgutil
import sys

import gcs.commands
from sim.errors import UserError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="treehop-gcs",
        description="treehop ground station: inspect maps, plan RRT* trajectories, fly them over MAVLink.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module_info in sorted(pkgutil.iter_modules(gcs.commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"gcs.commands.{module_info.name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
    except UserError as error:
        print(f"treehop-gcs: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("treehop-gcs: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
