"""`treehop-gcs`: the ground station's command line with `sweep` added (the console script's entry point).

The sweep flies the autopilot's vehicle in-process, which gcs may not import, so the command joins
the gcs's own commands here rather than in gcs/commands/.
"""

import os

os.environ.setdefault("MAVLINK20", "1")  # before anything imports pymavlink

import sys

from gcs import cli
from sweep import command


def main(argv: list[str] | None = None) -> int:
    return cli.main(argv, extra_commands=(command,))


if __name__ == "__main__":
    sys.exit(main())
