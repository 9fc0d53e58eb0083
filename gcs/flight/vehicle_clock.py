"""The vehicle's time between its telemetry stamps (pure): the last stamp, plus the wall time since it came at
the speed-up the stamps show.

The flight's waits and exchanges read the stamps themselves (`VehicleView.time_us`), which only
move when a stamped message arrives. A stream the vehicle times out on cannot wait for them: over
LP(20, 25) with the unread streams off, stamps come some 30 times a simulated second, a fifth of
them lost, so a 50 Hz setpoint stream paced on stamps alone would go out at their rate, in bursts.
Paced on this clock it keeps 50 Hz. `now_us(max_ahead_us)` stops extrapolating that far past
the last stamp: a setpoint stream should pause, not run ahead, when the vehicle falls silent.
"""

import math
from collections import deque

RATE_WINDOW_S = 1.0
"""Wall seconds of stamps the speed-up is measured over."""


class VehicleClock:
    """`on_stamp(time_us, wall_s)` for each stamp; `now_us(wall_s)` the vehicle's time estimated at `wall_s`."""

    def __init__(self) -> None:
        self._stamps: deque[tuple[float, int]] = deque()
        self.speedup = 1.0

    def on_stamp(self, time_us: int, wall_s: float) -> None:
        stamps = self._stamps
        if stamps and time_us <= stamps[-1][1]:
            return
        stamps.append((wall_s, time_us))
        while len(stamps) > 2 and wall_s - stamps[0][0] > RATE_WINDOW_S:
            stamps.popleft()
        (first_wall_s, first_us), (last_wall_s, last_us) = stamps[0], stamps[-1]
        if last_wall_s - first_wall_s > 0.0:
            self.speedup = (last_us - first_us) * 1e-6 / (last_wall_s - first_wall_s)

    def now_us(self, wall_s: float, max_ahead_us: float = math.inf) -> int:
        if not self._stamps:
            return 0
        last_wall_s, last_us = self._stamps[-1]
        ahead_us = max(0.0, wall_s - last_wall_s) * self.speedup * 1e6
        return last_us + int(min(ahead_us, max_ahead_us))
