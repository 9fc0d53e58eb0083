"""The failure detector: PX4's attitude check (commander/failure_detector, the FD_FAIL_R / FD_FAIL_P form), pure.

    detector = FailureDetector(params)
    event = detector.update(q_wxyz, armed, now_us)    # the event when it trips, else None
    detector.attitude_failure                         # the roll or the pitch is beyond its limit, held

The roll (pitch) of the estimated attitude beyond FD_FAIL_R (FD_FAIL_P) degrees must last
FD_FAIL_R_TTRI (FD_FAIL_P_TTRI) seconds of simulated time before it counts, and it clears as
soon as the attitude is back within the limit (PX4's hysteresis: a delay on rising only). A
limit of 0 turns that axis off. Disarmed, the detector is reset and reports nothing, as PX4's
commander runs it only while armed.
"""

from __future__ import annotations

import math

from autopilot.types import Event, ParamReader
from sim.frames import quat_to_euler
from sim.mavlink import MavSeverity

Quat = tuple[float, float, float, float]


class _RisingDelay:
    """True once the condition has held for the delay; false at once when it stops (PX4's systemlib::Hysteresis)."""

    def __init__(self) -> None:
        self.since_us: int | None = None
        self.state = False

    def update(self, condition: bool, delay_s: float, now_us: int) -> bool:
        if not condition:
            self.since_us, self.state = None, False
        elif self.since_us is None:
            self.since_us = now_us
        self.state = condition and now_us - self.since_us >= delay_s * 1e6  # type: ignore[operator]
        return self.state


class FailureDetector:
    def __init__(self, params: ParamReader) -> None:
        self._params = params
        self._roll = _RisingDelay()
        self._pitch = _RisingDelay()
        self.attitude_failure = False

    def reset(self) -> None:
        self._roll = _RisingDelay()
        self._pitch = _RisingDelay()
        self.attitude_failure = False

    def update(self, q_wxyz: Quat, armed: bool, now_us: int) -> Event | None:
        if not armed:
            self.reset()
            return None
        roll_rad, pitch_rad, _ = quat_to_euler(q_wxyz)
        get = self._params.get
        roll_deg, pitch_deg = abs(math.degrees(roll_rad)), abs(math.degrees(pitch_rad))
        max_roll_deg, max_pitch_deg = get("FD_FAIL_R"), get("FD_FAIL_P")
        roll = self._roll.update(0.0 < max_roll_deg < roll_deg, get("FD_FAIL_R_TTRI"), now_us)
        pitch = self._pitch.update(0.0 < max_pitch_deg < pitch_deg, get("FD_FAIL_P_TTRI"), now_us)
        tripped = (roll or pitch) and not self.attitude_failure
        self.attitude_failure = roll or pitch
        if not tripped:
            return None
        axis = f"roll {roll_deg:.0f} deg beyond FD_FAIL_R {max_roll_deg:g}" if roll else \
            f"pitch {pitch_deg:.0f} deg beyond FD_FAIL_P {max_pitch_deg:g}"
        return Event(now_us, MavSeverity.CRITICAL, f"Failure detector: attitude failure, {axis}")
