"""The .tlog writer: every MAVLink packet sent or received, in the format pymavlink's tools read.

A record is an 8-byte big-endian timestamp (microseconds since the Unix epoch) followed by the raw
MAVLink packet; there is no file header. Timestamps are the wall-clock time the autopilot started
plus the simulated time since boot, so a replay shows the flight at simulated speed.
"""

import struct
from pathlib import Path

_STAMP = struct.Struct(">Q")
# pymavlink reads the low two timestamp bits as a link id; keep them clear as its own writer does.
_LINK_BITS_MASK = ~3


class TlogWriter:
    """Appends timestamped packets to one .tlog file."""

    def __init__(self, path: Path, epoch_unix_us: int) -> None:
        self._file = open(path, "wb", buffering=64 * 1024)
        self._epoch_unix_us = epoch_unix_us
        self.records = 0

    def write(self, packet: bytes, sim_time_us: int) -> None:
        """Record one packet seen at `sim_time_us` (simulated microseconds since boot)."""
        stamp_us = (self._epoch_unix_us + sim_time_us) & _LINK_BITS_MASK
        self._file.write(_STAMP.pack(stamp_us))
        self._file.write(packet)
        self.records += 1

    def close(self) -> None:
        self._file.close()
