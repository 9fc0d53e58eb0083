"""MissionReporter: the vehicle's mission broadcasts, MISSION_CURRENT and MISSION_ITEM_REACHED (pure).

MISSION_CURRENT is built on request (the telemetry stream sends it at 1 Hz) and also sent at
once whenever the current item, the mission or its state changes (MAVSDK's
set_current_mission_item waits for it). Each MISSION_ITEM_REACHED is sent when it happens and
re-sent at 1 Hz up to REACHED_REPEATS times, as PX4 re-sends reached items for lossy links;
every recently reached item is repeated, not only the latest, because items of a short mission
are reached less than a second apart and the loss of the one sent before the next would be final.
The repeats keep their own 1 Hz schedule: items reached faster than that do not put them off
until the mission ends (and then come all at once).
"""

from autopilot.navigator.mission import MissionExecutive
from sim.mavlink import MissionMode, mavlink

from .store import MissionStore

REPEAT_PERIOD_US = 1_000_000
REACHED_REPEATS = 10
NO_MISSION_TOTAL = 65535


class MissionReporter:
    """`tick(now_us, in_mission_mode)` every loop returns the messages due; `current(...)` builds MISSION_CURRENT."""

    def __init__(self, store: MissionStore, executive: MissionExecutive) -> None:
        self._store, self._executive = store, executive
        self._current_key: tuple[int, int, int, bool] | None = None
        self._repeat_due_us = 0
        self._repeats_left: dict[int, int] = {}
        """Recently reached items (in the order reached) and how many repeats each has left."""

    def tick(self, now_us: int, in_mission_mode: bool) -> list[mavlink.MAVLink_message]:
        out = []
        for seq in self._executive.pop_reached():
            out.append(mavlink.MAVLink_mission_item_reached_message(seq))
            if not self._repeats_left:
                self._repeat_due_us = now_us + REPEAT_PERIOD_US
            self._repeats_left.pop(seq, None)
            self._repeats_left[seq] = REACHED_REPEATS
        if self._repeats_left and now_us >= self._repeat_due_us:
            out.extend(mavlink.MAVLink_mission_item_reached_message(seq) for seq in self._repeats_left)
            self._repeats_left = {seq: n - 1 for seq, n in self._repeats_left.items() if n > 1}
            self._repeat_due_us = now_us + REPEAT_PERIOD_US
        if self._key(in_mission_mode) != self._current_key:
            out.append(self.current(in_mission_mode))
        return out

    def current(self, in_mission_mode: bool) -> mavlink.MAVLink_message:
        """MISSION_CURRENT now: seq, total (65535 without a mission), mission_state and mission_mode."""
        store = self._store
        self._current_key = key = self._key(in_mission_mode)
        total = store.count if store.count else NO_MISSION_TOTAL
        mode = MissionMode.IN_MISSION if in_mission_mode else MissionMode.SUSPENDED
        return mavlink.MAVLink_mission_current_message(store.current_seq, total, key[2], mode)

    def _key(self, in_mission_mode: bool) -> tuple[int, int, int, bool]:
        store = self._store
        return (store.current_seq, store.revision, self._executive.mission_state(in_mission_mode), in_mission_mode)
