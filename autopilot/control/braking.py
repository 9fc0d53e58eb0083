"""A jerk-limited stop: the setpoint a mode entered at speed follows before it holds (pure).

PX4's flight tasks never jump the position setpoint to where the vehicle is when a hold, land
or return starts at speed: they brake along the current velocity to the stopping point with
limited acceleration and jerk, and hold there. A jump instead asks the cascade to stop dead from
2-3 m/s, which it can only do by overshooting and swinging back. This is that braking
reference: along the velocity direction, the deceleration rises from the present one at
`jerk_mps3` to `acc_mps2`, holds, and falls back to zero exactly as the speed reaches zero (an
S-curve), so the position, velocity and acceleration setpoints are all continuous.
NED metres, m/s, m/s^2, seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim import vec3
from sim.vec3 import Vec3


@dataclass(frozen=True, slots=True)
class BrakingState:
    """The braking reference at one instant: position (m), velocity (m/s), acceleration (m/s^2), NED."""

    pos_ned_m: Vec3
    vel_ned_mps: Vec3
    acc_ned_mps2: Vec3


class Braking:
    """The stop from `pos_ned_m` moving at `vel_ned_mps` and accelerating at `acc_ned_mps2`, from `start_us`.

    The deceleration starts from the present acceleration along the direction of travel (so a vehicle
    still speeding up is first eased off), which keeps the acceleration setpoint continuous too.
    """

    def __init__(self, pos_ned_m: Vec3, vel_ned_mps: Vec3, acc_ned_mps2: Vec3, acc_mps2: float, jerk_mps3: float,
                 start_us: int) -> None:
        if not (acc_mps2 > 0.0 and jerk_mps3 > 0.0):
            raise ValueError(f"braking needs a positive acceleration and jerk, not {acc_mps2} m/s^2, {jerk_mps3} m/s^3")
        self._start_us = start_us
        self._p0 = pos_ned_m
        speed = vec3.norm(vel_ned_mps)
        self._v0 = speed
        self._unit: Vec3 = vec3.unit(vel_ned_mps, fallback=vec3.ZERO)
        self._d0 = min(acc_mps2, -vec3.dot(acc_ned_mps2, self._unit))
        self._segments = _segments(speed, self._d0, acc_mps2, jerk_mps3)
        self.duration_s = sum(duration for duration, _ in self._segments)
        self.stop_ned_m = self._along(self._profile(self.duration_s)[0])

    def done(self, now_us: int) -> bool:
        """The reference has come to rest at `stop_ned_m`."""
        return (now_us - self._start_us) * 1e-6 >= self.duration_s

    def at(self, now_us: int) -> BrakingState:
        s, v, d = self._profile((now_us - self._start_us) * 1e-6)
        return BrakingState(self._along(s), vec3.scale(self._unit, v), vec3.scale(self._unit, -d))

    def _along(self, s_m: float) -> Vec3:
        return vec3.add(self._p0, vec3.scale(self._unit, s_m))

    def _profile(self, t_s: float) -> tuple[float, float, float]:
        """(distance m, speed m/s, deceleration m/s^2) along the direction of travel, t_s after the start."""
        s, v, d = 0.0, self._v0, self._d0
        left = max(t_s, 0.0)
        for duration, jerk in self._segments:
            tau = min(left, duration)
            s += v * tau - d * tau * tau / 2.0 - jerk * tau ** 3 / 6.0
            v -= d * tau + jerk * tau * tau / 2.0
            d += jerk * tau
            left -= tau
            if left <= 0.0:
                break
        return s, max(v, 0.0), d


def _segments(speed: float, d0: float, acc: float, jerk: float) -> list[tuple[float, float]]:
    """The stop as (duration s, rate of change of the deceleration m/s^3) pieces, from deceleration d0.

    The deceleration ramps from d0 to a peak (acc, or less for a short stop), holds there, and ramps
    back to zero just as the speed reaches zero."""
    if speed <= 0.0:
        return []
    if d0 > 0.0 and d0 * d0 > 2.0 * jerk * speed:
        # Already braking so hard that easing off at the jerk limit would stop too soon: ease off faster.
        return [(2.0 * speed / d0, -d0 * d0 / (2.0 * speed))]
    # Speed lost: (peak^2 - d0^2) / 2j rising, peak * hold, peak^2 / 2j falling.
    peak = min(acc, math.sqrt((2.0 * jerk * speed + d0 * d0) / 2.0))
    hold = max(0.0, (speed - (2.0 * peak * peak - d0 * d0) / (2.0 * jerk)) / peak)
    return [((peak - d0) / jerk, jerk), (hold, 0.0), (peak / jerk, -jerk)]
