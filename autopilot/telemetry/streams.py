"""Telemetry streams: which message is due on a link, at PX4's default rates, on simulated time (pure).

Each stream keeps its own next-due time and advances it by whole intervals from the due time,
not from when it was sent, so the average rate is exact even though messages leave on physics
step boundaries. A stream that fell behind skips ahead instead of bursting.
"""

import math
from collections.abc import Iterable, Mapping

from sim.mavlink import mavlink

# PX4 SITL's GCS link: mavlink_main.cpp NORMAL mode with px4-rc.mavlink's `mavlink stream -r 50` overrides.
GCS_RATES_HZ: Mapping[int, float] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 50.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 50.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 50.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 50.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 5.0,
    mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS: 0.5,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    mavlink.MAVLINK_MSG_ID_ALTITUDE: 1.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 0.5,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 1.0,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS: 2.0,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
}
# PX4's ONBOARD mode, used on the API link (14580+i -> 14540+i); "unlimited" GPS is the 10 Hz GPS rate.
ONBOARD_RATES_HZ: Mapping[int, float] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 5.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 100.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 50.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 30.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 50.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 10.0,
    mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 5.0,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 10.0,
    mavlink.MAVLINK_MSG_ID_ALTITUDE: 10.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 0.5,
    mavlink.MAVLINK_MSG_ID_HIGHRES_IMU: 50.0,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 10.0,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS: 5.0,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
}

MODE_STREAMS: frozenset[int] = frozenset({mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS})
"""Streams with nothing to send outside one mode (PX4 sends ORBIT_EXECUTION_STATUS only while orbiting)."""

STOPPED = -1
NOT_AVAILABLE = 0


class StreamSchedule:
    """The streams of one link: interval per message id (simulated us) and when each is next due."""

    def __init__(self, default_rates_hz: Mapping[int, float], available: Iterable[int], start_us: int = 0) -> None:
        self._default_us = {msg_id: round(1e6 / hz) for msg_id, hz in default_rates_hz.items()}
        self._available = frozenset(available) | frozenset(self._default_us)
        self._interval_us = dict(self._default_us)
        self._next_due_us = {msg_id: start_us for msg_id in self._default_us}
        self._next_any_us: float = start_us

    def is_available(self, msg_id: int) -> bool:
        return msg_id in self._available

    def interval_us(self, msg_id: int) -> int:
        """MESSAGE_INTERVAL's value: the interval, STOPPED (-1) or NOT_AVAILABLE (0)."""
        if msg_id not in self._available:
            return NOT_AVAILABLE
        return self._interval_us.get(msg_id, STOPPED)

    def set_interval(self, msg_id: int, interval_us: int, now_us: int) -> bool:
        """SET_MESSAGE_INTERVAL semantics: -1 stops, 0 restores the default, > 0 sets. False if unknown."""
        if msg_id not in self._available:
            return False
        if interval_us == 0:
            interval_us = self._default_us.get(msg_id, STOPPED)
        if interval_us < 0:
            self._interval_us.pop(msg_id, None)
            self._next_due_us.pop(msg_id, None)
        else:
            self._interval_us[msg_id] = interval_us
            self._next_due_us[msg_id] = now_us
            self._next_any_us = min(self._next_any_us, now_us)
        return True

    def due(self, now_us: int) -> list[int]:
        """The message ids to send now; each stream's next time moves on by its interval."""
        if now_us < self._next_any_us:
            return []
        due: list[int] = []
        next_any = math.inf
        for msg_id, due_us in self._next_due_us.items():
            if due_us <= now_us:
                due.append(msg_id)
                due_us += self._interval_us[msg_id]
                if due_us <= now_us:
                    due_us = now_us + self._interval_us[msg_id]
                self._next_due_us[msg_id] = due_us
            next_any = min(next_any, due_us)
        self._next_any_us = next_any
        return due
