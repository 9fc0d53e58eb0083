"""`treehop-gcs`: the ground station's command line."""

import os

os.environ.setdefault("MAVLINK20", "1")  # before anything imports pymavlink

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType

import gcs.commands
from sim.errors import UserError

PROG = "treehop-gcs"


class CommandParser(argparse.ArgumentParser):
    """No abbreviated flags (`--speed` is not `--speedup`), and a subcommand reports its own unknown flags.

    argparse hands a subcommand's unknown arguments back to the top parser, which would show the top
    usage; here the subcommand that was given them reports them with its own usage. Subparsers are
    made with this class too, so the rules hold at every level. `args.prog` names the innermost
    command, for the one error-line style `treehop-gcs fly: error: ...`.
    """

    def __init__(self, *args, **kwargs) -> None:
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)

    def parse_known_args(self, args=None, namespace=None):  # type: ignore[override]
        parsed, extras = super().parse_known_args(args, namespace)
        if extras:
            self.error(f"unrecognized arguments: {' '.join(extras)}")
        if getattr(parsed, "prog", None) is None:
            parsed.prog = self.prog
        return parsed, extras


def build_parser(extra_commands: Sequence[ModuleType] = ()) -> argparse.ArgumentParser:
    """Every module of gcs.commands, then `extra_commands` (modules with the same `register(subparsers)`)
    that a composition root outside gcs adds: `treehop-gcs sweep` (the sweep package) joins it this way."""
    parser = CommandParser(
        prog=PROG,
        description="treehop ground station: inspect maps, plan RRT* trajectories, fly them over MAVLink.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=CommandParser)
    for module_info in sorted(pkgutil.iter_modules(gcs.commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"gcs.commands.{module_info.name}").register(subparsers)
    for module in extra_commands:
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None, extra_commands: Sequence[ModuleType] = ()) -> int:
    args = build_parser(extra_commands).parse_args(argv)
    try:
        return int(args.run(args))
    except UserError as error:
        print(f"{args.prog}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{args.prog}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
