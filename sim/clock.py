"""Simulated time and the drivers that pace it.

Every component reads time from a `SimClock` in integer microseconds of simulated time since
boot; the main loop advances it one physics step at a time. A driver decides how simulated
time relates to the wall clock:

- `FreeRunningDriver`: as fast as the computer goes (tests, benchmarks); never waits.
- `RealTimeDriver(speedup)`: simulated time runs `speedup` times faster than the wall clock
  (1 = real time, as PX4_SIM_SPEED_FACTOR). It keeps an absolute schedule, wall time =
  anchor + sim time / speedup, so sleeping errors do not accumulate. If the loop falls more
  than `max_catch_up_s` of simulated time behind (the machine stalled it), the schedule is
  re-anchored at the present instead of sprinting to catch up, and `late_count` counts it:
  simulated time pauses, as a lockstep simulator's does. A longer sprint would be a burst of
  simulated time no client can answer in (at 20x, 1 s of it passes in 50 ms of wall time); the
  default 0.5 s stays under the 1 s OFFBOARD stream timeout, yet rides out the few-millisecond
  stalls of a busy or virtual machine that a shorter one turns into lost time (at 20x, 0.1 s of
  simulated time is 5 ms of wall time).

`--speedup max` (`parse_speedup("max")` is `SPEEDUP_MAX`, infinity) selects the free-running
driver: the loop runs as fast as the machine goes and the autopilot reports the speed it
achieved. A number above `MAX_SPEEDUP` is refused: no machine keeps that schedule, and a
driver that re-anchors on every step would only hide that behind a count.

The real-time driver is the only thing in treehop that reads the wall clock.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from typing import Protocol

from sim.errors import UserError

MAX_SPEEDUP = 1000.0
SPEEDUP_MAX = math.inf  # `--speedup max`: as fast as the machine goes


def parse_speedup(text: str) -> float:
    """`--speedup` text: a factor in (0, MAX_SPEEDUP], or `max` (SPEEDUP_MAX)."""
    if text.strip().lower() == "max":
        return SPEEDUP_MAX
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 < value <= MAX_SPEEDUP):
        raise argparse.ArgumentTypeError(
            f"--speedup {text!r}: give a factor above 0 and at most {MAX_SPEEDUP:g} (1 = real time), "
            f"or max to run as fast as the machine goes")
    return value


def format_speedup(speedup: float) -> str:
    return "max" if speedup == SPEEDUP_MAX else f"{speedup:g}x"


def make_driver(speedup: float) -> RealTimeDriver | FreeRunningDriver:
    """The driver for a `--speedup` value from `parse_speedup`."""
    return FreeRunningDriver() if speedup == SPEEDUP_MAX else RealTimeDriver(speedup)


class Clock(Protocol):
    def now_us(self) -> int: ...


class SimClock:
    """Simulated microseconds since boot, advanced explicitly."""

    def __init__(self, start_us: int = 0) -> None:
        self._now_us = start_us

    def now_us(self) -> int:
        return self._now_us

    def advance_us(self, dt_us: int) -> int:
        """Move time forward by dt_us (> 0) and return the new time."""
        if dt_us <= 0:
            raise ValueError(f"simulated time only moves forward: dt_us = {dt_us}")
        self._now_us += dt_us
        return self._now_us


class FreeRunningDriver:
    """Simulated time is due as soon as it is asked for."""

    late_count = 0

    def seconds_until(self, sim_time_us: int) -> float:
        return 0.0

    def wait_until(self, sim_time_us: int) -> None:
        return None


class RealTimeDriver:
    """Paces simulated time at `speedup` times the wall clock (see the module docstring)."""

    def __init__(self, speedup: float = 1.0, *, max_catch_up_s: float = 0.5,
                 wall_s: Callable[[], float] = time.monotonic, sleep_s: Callable[[float], None] = time.sleep) -> None:
        if not (isinstance(speedup, (int, float)) and math.isfinite(speedup) and speedup > 0.0):
            raise UserError(f"speed-up {speedup!r}: must be a positive number (1 = real time)")
        self.speedup = float(speedup)
        self._max_lag_s = max_catch_up_s / self.speedup  # on the wall clock
        self._wall_s = wall_s
        self._sleep_s = sleep_s
        self._anchor: tuple[float, int] | None = None
        self.late_count = 0

    def seconds_until(self, sim_time_us: int) -> float:
        """Wall seconds until sim_time_us is due (negative when late). The first call anchors the schedule."""
        now = self._wall_s()
        if self._anchor is None:
            self._anchor = (now, sim_time_us)
        wall0, sim0 = self._anchor
        remaining = wall0 + (sim_time_us - sim0) * 1e-6 / self.speedup - now
        if remaining < -self._max_lag_s:
            self._anchor = (now, sim_time_us)
            self.late_count += 1
            return 0.0
        return remaining

    def wait_until(self, sim_time_us: int) -> None:
        """Sleep until sim_time_us is due on the wall clock."""
        remaining = self.seconds_until(sim_time_us)
        if remaining > 0.0:
            self._sleep_s(remaining)
