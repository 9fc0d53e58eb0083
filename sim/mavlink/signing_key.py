"""Signing key files: 32 bytes, raw or as 64 hex digits (what `treehop-gcs keygen` writes).

MAVProxy's `signing setup PASSPHRASE` uses sha256(PASSPHRASE) as the key; `key_from_passphrase`
gives the same bytes, so a key file can hold a MAVProxy key as hex.
"""

import hashlib
import os
import stat
from pathlib import Path

from sim.errors import UserError
from sim.mavlink.signing import KEY_BYTES


def key_from_passphrase(passphrase: str) -> bytes:
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def parse_key(data: bytes, what: str) -> bytes:
    """A key file's contents: 32 raw bytes, or 64 hex digits (whitespace around them ignored)."""
    if len(data) == KEY_BYTES:
        return bytes(data)
    try:
        key = bytes.fromhex(data.strip().decode("ascii"))
    except (UnicodeDecodeError, ValueError):
        key = b""
    if len(key) != KEY_BYTES:
        raise UserError(f"{what}: a signing key is {KEY_BYTES} bytes, raw or as {2 * KEY_BYTES} hex digits "
                        "(make one with `treehop-gcs keygen FILE`)")
    return key


def read_key_file(path: Path) -> bytes:
    """The key in `path` (UserError naming the file when it is missing or not a key)."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise UserError(f"--signing-key {path}: {exc.strerror}") from None
    return parse_key(data, f"--signing-key {path}")


def write_key_file(path: Path, key: bytes) -> None:
    """A new key file of 64 hex digits, readable by its owner only; never overwrites an existing file."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, stat.S_IRUSR | stat.S_IWUSR)
    except OSError as exc:
        raise UserError(f"{path}: {exc.strerror}: choose a new file name (an existing key is never overwritten)") \
            from None
    with os.fdopen(fd, "w") as file:
        file.write(key.hex() + "\n")
