"""The state folder: what one instance keeps across restarts, as PX4 SITL keeps a folder per instance.

Its files, each replaced whole and atomically (written to a temporary file in the same folder,
fsync'ed, renamed over the old one, then the folder fsync'ed), so a kill at any moment leaves the
old file or the new one, never a mix:
- `params.json`: the parameters that differ from their defaults;
- `mission.bin`: the stored mission, each item in MISSION_ITEM_INT's encoding (floats as float32
  bits, so it comes back bit for bit), with a CRC32 of the whole;
- `fence.bin` and `rally.bin`: the uploaded geofence and rally points (mission types FENCE and RALLY), in the
  same encoding (PX4 keeps both in the dataman beside the mission, so they survive a restart too);
- `mavlink-signing.bin` (mode 0600, as PX4's key file): 32 bytes of key (zeros when the key came
  from --signing-key, which is never copied) and the signing timestamp, uint64 little endian.
A file that is unreadable or fails its check is set aside as `NAME.bad` and reported, and the
instance starts with defaults for that part.
"""

import json
import os
import stat
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

from sim.errors import UserError
from sim.mavlink import MissionItem
from sim.mavlink.signing import DISABLED_KEY, KEY_BYTES

PARAMS_FILE, MISSION_FILE, SIGNING_FILE = "params.json", "mission.bin", "mavlink-signing.bin"
FENCE_FILE, RALLY_FILE = "fence.bin", "rally.bin"
_MISSION_MAGIC, _FENCE_MAGIC, _RALLY_MAGIC = b"THM1", b"THF1", b"THR1"
_ITEM = struct.Struct("<HBHBBffffiifB")
_COUNT = struct.Struct("<I")
_CRC = struct.Struct("<I")
_TIMESTAMP = struct.Struct("<Q")


def atomic_write(path: Path, data: bytes, mode: int = 0o644) -> None:
    """Replace `path` with `data`: old or new contents survive a crash at any point, never a mix."""
    temporary = path.with_name(f".{path.name}.tmp")
    fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, mode)
    try:
        os.write(fd, data)
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(temporary, path)
    folder = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)


@dataclass(frozen=True, slots=True)
class SigningState:
    key: bytes | None
    timestamp: int


class StateDir:
    """Load and save one instance's parameters, mission, fence, rally points and signing state."""

    def __init__(self, path: Path) -> None:
        try:
            path.mkdir(parents=True, exist_ok=True, mode=0o700)
        except OSError as exc:
            raise UserError(f"--state-dir {path}: {exc.strerror}: choose a folder you can write") from None
        self.path = path
        self.problems: list[str] = []

    def load_params(self) -> dict[str, float | int]:
        data = self._read(PARAMS_FILE)
        if data is None:
            return {}
        try:
            values = json.loads(data)["params"]
            if isinstance(values, dict) and all(isinstance(v, (int, float)) for v in values.values()):
                return values
        except (ValueError, KeyError, TypeError):
            pass
        self._bad(PARAMS_FILE, "not a parameter file")
        return {}

    def save_params(self, values: dict[str, float | int]) -> None:
        atomic_write(self.path / PARAMS_FILE, json.dumps({"params": values}, indent=1, sort_keys=True).encode())

    def load_mission(self) -> tuple[MissionItem, ...]:
        return self._load_items(MISSION_FILE, _MISSION_MAGIC, "not a mission file")

    def save_mission(self, items: tuple[MissionItem, ...]) -> None:
        self._save_items(MISSION_FILE, _MISSION_MAGIC, items)

    def load_fence(self) -> tuple[MissionItem, ...]:
        return self._load_items(FENCE_FILE, _FENCE_MAGIC, "not a fence file")

    def save_fence(self, items: tuple[MissionItem, ...]) -> None:
        self._save_items(FENCE_FILE, _FENCE_MAGIC, items)

    def load_rally(self) -> tuple[MissionItem, ...]:
        return self._load_items(RALLY_FILE, _RALLY_MAGIC, "not a rally file")

    def save_rally(self, items: tuple[MissionItem, ...]) -> None:
        self._save_items(RALLY_FILE, _RALLY_MAGIC, items)

    def _load_items(self, name: str, magic: bytes, what: str) -> tuple[MissionItem, ...]:
        data = self._read(name)
        if data is None:
            return ()
        header = len(magic) + _COUNT.size
        if len(data) >= header + _CRC.size and data.startswith(magic):
            (count,) = _COUNT.unpack_from(data, len(magic))
            body = data[:-_CRC.size]
            if len(body) == header + count * _ITEM.size and _CRC.unpack_from(data, len(body))[0] == zlib.crc32(body):
                return tuple(MissionItem(*_ITEM.unpack_from(body, header + i * _ITEM.size)) for i in range(count))
        self._bad(name, what)
        return ()

    def _save_items(self, name: str, magic: bytes, items: tuple[MissionItem, ...]) -> None:
        body = magic + _COUNT.pack(len(items)) + b"".join(
            _ITEM.pack(i.seq, i.frame, i.command, i.current, i.autocontinue, i.param1, i.param2, i.param3,
                       i.param4, i.x, i.y, i.z, i.mission_type) for i in items)
        atomic_write(self.path / name, body + _CRC.pack(zlib.crc32(body)))

    def load_signing(self) -> SigningState:
        data = self._read(SIGNING_FILE)
        if data is None:
            return SigningState(None, 0)
        if len(data) != KEY_BYTES + _TIMESTAMP.size:
            self._bad(SIGNING_FILE, "not a signing state file")
            return SigningState(None, 0)
        key = data[:KEY_BYTES]
        return SigningState(None if key == DISABLED_KEY else key, _TIMESTAMP.unpack_from(data, KEY_BYTES)[0])

    def save_signing(self, state: SigningState) -> None:
        data = (state.key or DISABLED_KEY) + _TIMESTAMP.pack(state.timestamp)
        atomic_write(self.path / SIGNING_FILE, data, stat.S_IRUSR | stat.S_IWUSR)

    def _read(self, name: str) -> bytes | None:
        try:
            return (self.path / name).read_bytes()
        except FileNotFoundError:
            return None
        except OSError as exc:
            self.problems.append(f"{name}: {exc.strerror}")
            return None

    def _bad(self, name: str, what: str) -> None:
        os.replace(self.path / name, self.path / f"{name}.bad")
        self.problems.append(f"{name}: {what}; set aside as {name}.bad, starting from defaults")
