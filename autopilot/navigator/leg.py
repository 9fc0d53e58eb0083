"""Leg: a reference point moving along one straight path segment with a speed profile (pure).

A leg starts at the speed the reference has and ends at `end_mps` (0 for a stop). When the
mean of the two is within SPREAD_TOLERANCE of the leg's own speed, as along a densely sampled
planner trajectory, the speed changes at one constant path acceleration spread over the whole
leg, which flies the leg in the time the plan gave it. Otherwise (sparse waypoints, stops) it
goes to the leg's speed, cruises, and changes to the end speed just in time, braking to rest
exactly at the end of a stop. Path accelerations are limited to `accel_mps2` (MPC_ACC_HOR).

The reference moves at the leg's constant acceleration, but a spread leg's acceleration
feed-forward runs linearly from `ff_start_mps2` to `ff_end_mps2` (the means with the legs
either side), and its velocity feed-forward turns from `tangent_start` to `tangent_end` (the
mean directions of the legs either side), so along a dense trajectory the feed-forward is
continuous, as the plan's is.
"""

import math
from dataclasses import dataclass

from sim import vec3
from sim.vec3 import Vec3

_EPS_M = 1e-9
SPREAD_TOLERANCE = 0.15


@dataclass(slots=True)
class Leg:
    """From `start_ned_m` to `end_ned_m` at `cruise_mps`, arriving with `end_mps`; curvatures in 1/m."""

    start_ned_m: Vec3
    end_ned_m: Vec3
    cruise_mps: float
    end_mps: float
    accel_mps2: float
    curvature_start_per_m: Vec3 = (0.0, 0.0, 0.0)
    curvature_end_per_m: Vec3 = (0.0, 0.0, 0.0)
    speed_mps: float = 0.0
    s_m: float = 0.0
    accel_now_mps2: float = 0.0
    length_m: float = 0.0
    dir_ned: Vec3 = (0.0, 0.0, 0.0)
    ff_start_mps2: float | None = None
    ff_end_mps2: float | None = None
    tangent_start: Vec3 | None = None
    tangent_end: Vec3 | None = None
    _spread: bool | None = None

    def __post_init__(self) -> None:
        delta = vec3.sub(self.end_ned_m, self.start_ned_m)
        self.length_m = math.sqrt(sum(d * d for d in delta))
        if self.length_m > _EPS_M:
            self.dir_ned = vec3.as_vec3(d / self.length_m for d in delta)

    @property
    def stop(self) -> bool:
        return self.end_mps == 0.0

    @property
    def done(self) -> bool:
        return self.s_m >= self.length_m - _EPS_M

    def advance(self, dt_s: float) -> float:
        """Move the reference on by dt_s seconds; returns the part of dt_s left over after the leg ended."""
        if self.done:
            self._finish()
            return dt_s
        if self._spread is None:
            mean_mps = 0.5 * (self.speed_mps + self.end_mps)
            self._spread = abs(mean_mps - self.cruise_mps) <= SPREAD_TOLERANCE * self.cruise_mps
        accel, level_off = self._path_accel()
        speed = self.speed_mps + accel * dt_s
        if level_off and (speed - self.cruise_mps) * accel > 0.0:
            speed = self.cruise_mps
        ds = 0.5 * (self.speed_mps + max(speed, 0.0)) * dt_s
        remaining = self.length_m - self.s_m
        if ds < remaining - _EPS_M and (speed > 0.0 or accel >= 0.0):
            self.s_m, self.speed_mps, self.accel_now_mps2 = self.s_m + ds, speed, accel
            return 0.0
        used = _time_to_cover(remaining, self.speed_mps, accel, dt_s)
        self.speed_mps = max(self.speed_mps + accel * used, 0.0)
        self._finish()
        return max(dt_s - used, 0.0)

    def nominal_accel_mps2(self) -> float:
        """The constant path acceleration that takes the current speed to end_mps over the whole leg."""
        if self.length_m <= _EPS_M:
            return 0.0
        accel = (self.end_mps ** 2 - self.speed_mps ** 2) / (2.0 * self.length_m)
        return min(max(accel, -self.accel_mps2), self.accel_mps2)

    def sample(self) -> tuple[Vec3, Vec3, Vec3]:
        """Reference (position, velocity, acceleration) in NED, including the centripetal feed-forward."""
        s, v = self.s_m, self.speed_mps
        pos = vec3.as_vec3(p + d * s for p, d in zip(self.start_ned_m, self.dir_ned, strict=True))
        frac = s / self.length_m if self.length_m > _EPS_M else 1.0
        heading = self.dir_ned
        if self._spread and self.tangent_start is not None and self.tangent_end is not None:
            blended = vec3.as_vec3(a + (b - a) * frac
                                   for a, b in zip(self.tangent_start, self.tangent_end, strict=True))
            heading = vec3.unit(blended, heading)
        vel = vec3.scale(heading, v)
        curv = vec3.as_vec3(a + (b - a) * frac
                            for a, b in zip(self.curvature_start_per_m, self.curvature_end_per_m, strict=True))
        tangential = self.accel_now_mps2
        if self._spread and self.ff_start_mps2 is not None and self.ff_end_mps2 is not None:
            tangential = self.ff_start_mps2 + (self.ff_end_mps2 - self.ff_start_mps2) * frac
        acc = vec3.as_vec3(d * tangential + c * v * v for d, c in zip(heading, curv, strict=True))
        return pos, vel, acc

    def _finish(self) -> None:
        self.s_m = self.length_m
        if self.stop:
            self.speed_mps = 0.0
        self.accel_now_mps2 = 0.0

    def _path_accel(self) -> tuple[float, bool]:
        """(path acceleration now, whether it is levelling off at the cruise speed)."""
        remaining = max(self.length_m - self.s_m, _EPS_M)
        v, a_max = self.speed_mps, self.accel_mps2
        to_end = (self.end_mps ** 2 - v * v) / (2.0 * remaining)  # constant acceleration that meets end_mps
        if self._spread:
            return min(max(to_end, -a_max), a_max), False
        if to_end <= -a_max:
            return to_end, False  # brake now, exactly onto the end speed
        if to_end >= a_max:
            return a_max, False
        if abs(v - self.cruise_mps) < 1e-9:
            return 0.0, False
        return (a_max if v < self.cruise_mps else -a_max), True


def _time_to_cover(distance_m: float, speed_mps: float, accel_mps2: float, limit_s: float) -> float:
    """Time to travel distance_m from speed_mps at constant accel_mps2 (limit_s if it never gets there)."""
    if abs(accel_mps2) < 1e-12:
        return distance_m / speed_mps if speed_mps > 0 else limit_s
    disc = speed_mps * speed_mps + 2.0 * accel_mps2 * distance_m
    if disc < 0.0:
        return limit_s
    return min((-speed_mps + math.sqrt(disc)) / accel_mps2, limit_s)
