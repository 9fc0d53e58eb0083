"""MissionReporter: the vehicle's mission broadcasts, MISSION_CURRENT and MISSION_ITEM_REACHED (pure).

MISSION_CURRENT goes out at 1 Hz and at once whenever the current item, the mission or its
state changes (MAVSDK's set_current_mission_item waits for it). Each MISSION_ITEM_REACHED is
sent when it happens, and the latest one is repeated at 1 Hz up to REACHED_REPEATS times, as
PX4 does, so a lossy link still learns the mission's progress.
"""

from pymavlink.dialects.v20 import common as mavlink

from .executive import MissionExecutive
from .store import MissionStore

PERIOD_US = 1_000_000
REACHED_REPEATS = 10
NO_MISSION_TOTAL = 65535
MISSION_MODE_IN_MISSION, MISSION_MODE_SUSPENDED = 1, 2


class MissionReporter:
    """Call `tick(now_us, in_mission_mode)` every loop; it returns the messages to broadcast."""

    def __init__(self, store: MissionStore, executive: MissionExecutive) -> None:
        self._store, self._executive = store, executive
        self._current_key: tuple[int, int, int, int] | None = None
        self._current_sent_us = 0
        self._last_reached: int | None = None
        self._reached_sent_us = 0
        self._repeats_left = 0

    def tick(self, now_us: int, in_mission_mode: bool) -> list[mavlink.MAVLink_message]:
        out = []
        for seq in self._executive.pop_reached():
            out.append(mavlink.MAVLink_mission_item_reached_message(seq))
            self._last_reached, self._reached_sent_us, self._repeats_left = seq, now_us, REACHED_REPEATS
        if self._repeats_left and now_us - self._reached_sent_us >= PERIOD_US:
            out.append(mavlink.MAVLink_mission_item_reached_message(self._last_reached))
            self._reached_sent_us, self._repeats_left = now_us, self._repeats_left - 1
        store = self._store
        state = self._executive.mission_state(in_mission_mode)
        key = (store.current_seq, store.revision, state, in_mission_mode)
        if key != self._current_key or now_us - self._current_sent_us >= PERIOD_US:
            total = store.count if store.count else NO_MISSION_TOTAL
            mode = MISSION_MODE_IN_MISSION if in_mission_mode else MISSION_MODE_SUSPENDED
            out.append(mavlink.MAVLink_mission_current_message(store.current_seq, total, state, mode))
            self._current_key, self._current_sent_us = key, now_us
        return out
