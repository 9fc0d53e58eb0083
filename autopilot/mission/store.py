"""The stored mission: items exactly as MISSION_ITEM_INT carried them, replaced only as a whole."""

import zlib
from dataclasses import dataclass

from sim.mavlink import MissionItem

MISSION_CAPACITY = 2000
"""The most items one mission may hold; a MISSION_COUNT above it gets MAV_MISSION_NO_SPACE."""


@dataclass(frozen=True, slots=True)
class Mission:
    """An accepted mission. `opaque_id` is the CRC32 of its items (0 for the empty mission), as PX4 sends it."""

    items: tuple[MissionItem, ...] = ()
    opaque_id: int = 0

    @classmethod
    def of(cls, items: tuple[MissionItem, ...]) -> "Mission":
        if not items:
            return cls()
        return cls(items, zlib.crc32(b"".join(item.packed() for item in items)) or 1)


class MissionStore:
    """The vehicle's one mission and its current item.

    `revision` changes whenever the mission is replaced or the current item is set from outside,
    so the executive knows to take up the new current item; the executive's own progress
    (`advance`) leaves it alone.
    """

    def __init__(self) -> None:
        self.mission = Mission()
        self.current_seq = 0
        self.revision = 0

    @property
    def count(self) -> int:
        return len(self.mission.items)

    def replace(self, items: tuple[MissionItem, ...]) -> None:
        """Swap in a whole accepted mission; its current item is the one flagged current (else 0)."""
        self.mission = Mission.of(items)
        self.current_seq = next((item.seq for item in items if item.current), 0)
        self.revision += 1

    def clear(self) -> None:
        self.replace(())

    def set_current(self, seq: int) -> bool:
        """Make `seq` the current item (a GCS request). False, and nothing changes, if it is out of range."""
        if not 0 <= seq < self.count:
            return False
        self.current_seq = seq
        self.revision += 1
        return True

    def advance(self, seq: int) -> None:
        """The executive moved on to item `seq`; past the end it stays on the last item, as PX4 reports it."""
        self.current_seq = min(max(seq, 0), max(self.count - 1, 0))
