"""A jerk-limited stop: the setpoint a mode entered at speed follows before it holds (pure).

PX4's flight tasks never jump the position setpoint to where the vehicle is when a hold, land
or return starts at speed: they brake along the current velocity to the stopping point with
limited acceleration and jerk, and hold there. A jump instead asks the cascade to stop dead from
2-3 m/s, which it can only do by overshooting and swinging back. This is that braking
reference: along the velocity direction, the deceleration rises at `jerk_mps3` to `acc_mps2`,
holds, and falls back to zero exactly as the speed reaches zero (an S-curve), so the position,
velocity and acceleration setpoints are all continuous. NED metres, m/s, m/s^2, seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class BrakingState:
    """The braking reference at one instant: position (m), velocity (m/s), acceleration (m/s^2), NED."""

    pos_ned_m: Vec3
    vel_ned_mps: Vec3
    acc_ned_mps2: Vec3


class Braking:
    """The stop from `pos_ned_m` moving at `vel_ned_mps`, started at `start_us` (simulated microseconds)."""

    def __init__(self, pos_ned_m: Vec3, vel_ned_mps: Vec3, acc_mps2: float, jerk_mps3: float, start_us: int) -> None:
        if not (acc_mps2 > 0.0 and jerk_mps3 > 0.0):
            raise ValueError(f"braking needs a positive acceleration and jerk, not {acc_mps2} m/s^2, {jerk_mps3} m/s^3")
        self._start_us = start_us
        self._p0 = pos_ned_m
        speed = math.sqrt(sum(v * v for v in vel_ned_mps))
        self._v0 = speed
        self._unit: Vec3 = (0.0, 0.0, 0.0) if speed == 0.0 else tuple(v / speed for v in vel_ned_mps)  # type: ignore[assignment]
        self._jerk = jerk_mps3
        # A short stop never reaches acc_mps2: its deceleration peaks at sqrt(v0 * jerk).
        self._acc = min(acc_mps2, math.sqrt(speed * jerk_mps3))
        self._ramp_s = self._acc / jerk_mps3
        self._hold_s = 0.0 if self._acc == 0.0 else max(0.0, speed / self._acc - self._ramp_s)
        self.duration_s = 2.0 * self._ramp_s + self._hold_s
        self.stop_ned_m = self._along(self._profile(self.duration_s)[0])

    def done(self, now_us: int) -> bool:
        """The reference has come to rest at `stop_ned_m`."""
        return (now_us - self._start_us) * 1e-6 >= self.duration_s

    def at(self, now_us: int) -> BrakingState:
        s, v, a = self._profile((now_us - self._start_us) * 1e-6)
        u = self._unit
        return BrakingState(self._along(s), (u[0] * v, u[1] * v, u[2] * v), (-u[0] * a, -u[1] * a, -u[2] * a))

    def _along(self, s_m: float) -> Vec3:
        p, u = self._p0, self._unit
        return (p[0] + u[0] * s_m, p[1] + u[1] * s_m, p[2] + u[2] * s_m)

    def _profile(self, t_s: float) -> tuple[float, float, float]:
        """(distance m, speed m/s, deceleration m/s^2) along the direction of travel, t_s after the start."""
        j, a, ramp, hold = self._jerk, self._acc, self._ramp_s, self._hold_s
        t = min(max(t_s, 0.0), self.duration_s)
        # Rising deceleration.
        t1 = min(t, ramp)
        s, v = self._v0 * t1 - j * t1 ** 3 / 6.0, self._v0 - 0.5 * j * t1 * t1
        if t <= ramp:
            return s, v, j * t1
        # Constant deceleration.
        t2 = min(t - ramp, hold)
        s, v = s + v * t2 - 0.5 * a * t2 * t2, v - a * t2
        if t <= ramp + hold:
            return s, v, a
        # Falling deceleration, reaching zero speed at the end.
        t3 = t - ramp - hold
        s, v = s + v * t3 - 0.5 * a * t3 * t3 + j * t3 ** 3 / 6.0, v - a * t3 + 0.5 * j * t3 * t3
        return s, max(v, 0.0), a - j * t3
