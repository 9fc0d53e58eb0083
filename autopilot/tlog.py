"""The .tlog writer: every MAVLink packet sent or received, in the format pymavlink's tools read.

A record is an 8-byte big-endian timestamp (microseconds since the Unix epoch) followed by the raw
MAVLink packet; there is no file header. Timestamps are the wall-clock time the autopilot started
plus the simulated time since boot, so a replay shows the flight at simulated speed; the low two
bits of a stamp name the link (0 GCS, 1 API, 2-3 the first --out links). A message sent on every link is
recorded once. Signed frames are recorded without their signature (sim.mavlink.signing.without_signature),
as the signing specification asks of logs.
"""

import struct
from pathlib import Path

from sim.mavlink.signing import without_signature

_STAMP = struct.Struct(">Q")
# pymavlink reads the low two timestamp bits as the link a packet travelled (`msg._link`).
_LINK_BITS = 3


class TlogWriter:
    """Appends timestamped packets to one .tlog file."""

    def __init__(self, path: Path, epoch_unix_us: int) -> None:
        self._file = open(path, "wb", buffering=64 * 1024)
        self._epoch_unix_us = epoch_unix_us
        self._last_stamp_us = 0
        self.records = 0

    def write(self, packet: bytes, sim_time_us: int, link_id: int = 0) -> None:
        """Record one packet seen at `sim_time_us` (simulated microseconds since boot) on link `link_id` (0-3)."""
        stamp_us = ((self._epoch_unix_us + sim_time_us) & ~_LINK_BITS) | (link_id & _LINK_BITS)
        if stamp_us < self._last_stamp_us:  # same microsecond, lower link id: keep the file in time order
            stamp_us = ((self._last_stamp_us & ~_LINK_BITS) + _LINK_BITS + 1) | (link_id & _LINK_BITS)
        self._last_stamp_us = stamp_us
        self._file.write(_STAMP.pack(stamp_us) + without_signature(packet))
        self.records += 1

    def close(self) -> None:
        self._file.close()
