"""`treehop-gcs keygen FILE`: a new MAVLink 2 signing key (32 random bytes as 64 hex digits, mode 0600)."""

import argparse
import pathlib
import secrets

from sim.mavlink.signing import KEY_BYTES
from sim.mavlink.signing_key import write_key_file


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "keygen", help="write a new MAVLink 2 signing key",
        description="Write 32 random bytes as 64 hex digits to FILE, readable by you only; an existing file is "
                    "never overwritten. Give the file to `treehop-autopilot --signing-key` and "
                    "`treehop-gcs fly --signing-key`.")
    parser.add_argument("file", type=pathlib.Path, help="the key file to create")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    write_key_file(args.file, secrets.token_bytes(KEY_BYTES))
    print(f"wrote a new signing key to {args.file} (keep it secret: whoever has it can command the vehicle)")
    return 0
