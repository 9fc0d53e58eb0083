"""Leg: a reference point moving along one straight path segment with a speed profile (pure).

Flown-through legs change speed at a constant path acceleration spread over the whole leg, so a
densely sampled planner trajectory (each waypoint carrying its planned speed) is reproduced
with its timing. Legs that end in a stop cruise and then brake to rest exactly at the end.
Path accelerations are limited to `accel_mps2` (MPC_ACC_HOR).
"""

import math
from dataclasses import dataclass

Vec3 = tuple[float, float, float]
_EPS_M = 1e-9


@dataclass(slots=True)
class Leg:
    """From `start_ned_m` to `end_ned_m`; `end_mps` is the speed to arrive with (0 when `stop`)."""

    start_ned_m: Vec3
    end_ned_m: Vec3
    cruise_mps: float
    end_mps: float
    stop: bool
    accel_mps2: float
    curvature_start_pm: Vec3 = (0.0, 0.0, 0.0)
    curvature_end_pm: Vec3 = (0.0, 0.0, 0.0)
    speed_mps: float = 0.0
    s_m: float = 0.0
    accel_now_mps2: float = 0.0
    length_m: float = 0.0
    dir_ned: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        delta = tuple(b - a for a, b in zip(self.start_ned_m, self.end_ned_m))
        self.length_m = math.sqrt(sum(d * d for d in delta))
        if self.length_m > _EPS_M:
            self.dir_ned = tuple(d / self.length_m for d in delta)

    @property
    def done(self) -> bool:
        return self.s_m >= self.length_m - _EPS_M

    def advance(self, dt_s: float) -> float:
        """Move the reference on by dt_s seconds; returns the part of dt_s left over after the leg ended."""
        if self.done:
            self._finish()
            return dt_s
        accel = self._path_accel()
        speed = self.speed_mps + accel * dt_s
        if self.stop and accel > 0.0:
            speed = min(speed, max(self.cruise_mps, self.speed_mps))  # level off at cruise, not beyond
        ds = 0.5 * (self.speed_mps + max(speed, 0.0)) * dt_s
        remaining = self.length_m - self.s_m
        if ds < remaining - _EPS_M and (speed > 0.0 or accel >= 0.0):
            self.s_m, self.speed_mps, self.accel_now_mps2 = self.s_m + ds, speed, accel
            return 0.0
        used = _time_to_cover(remaining, self.speed_mps, accel, dt_s)
        self.speed_mps = max(self.speed_mps + accel * used, 0.0)
        self._finish()
        return max(dt_s - used, 0.0)

    def sample(self) -> tuple[Vec3, Vec3, Vec3]:
        """Reference (position, velocity, acceleration) in NED, including the centripetal feed-forward."""
        s, v = self.s_m, self.speed_mps
        pos = tuple(p + d * s for p, d in zip(self.start_ned_m, self.dir_ned))
        vel = tuple(d * v for d in self.dir_ned)
        frac = s / self.length_m if self.length_m > _EPS_M else 1.0
        curv = tuple(a + (b - a) * frac for a, b in zip(self.curvature_start_pm, self.curvature_end_pm))
        acc = tuple(d * self.accel_now_mps2 + c * v * v for d, c in zip(self.dir_ned, curv))
        return pos, vel, acc

    def _finish(self) -> None:
        self.s_m = self.length_m
        if self.stop:
            self.speed_mps = 0.0
        self.accel_now_mps2 = 0.0

    def _path_accel(self) -> float:
        remaining = max(self.length_m - self.s_m, _EPS_M)
        v, a_max = self.speed_mps, self.accel_mps2
        if not self.stop:
            return min(max((self.end_mps ** 2 - v * v) / (2.0 * remaining), -a_max), a_max)
        if v * v >= 2.0 * a_max * remaining:
            return -v * v / (2.0 * remaining)  # brake to rest exactly at the end
        if v < self.cruise_mps:
            return a_max
        return -a_max if v > self.cruise_mps + 1e-6 else 0.0


def _time_to_cover(distance_m: float, speed_mps: float, accel_mps2: float, limit_s: float) -> float:
    """Time to travel distance_m from speed_mps at constant accel_mps2 (limit_s if it never gets there)."""
    if abs(accel_mps2) < 1e-12:
        return distance_m / speed_mps if speed_mps > 0 else limit_s
    disc = speed_mps * speed_mps + 2.0 * accel_mps2 * distance_m
    if disc < 0.0:
        return limit_s
    return min((-speed_mps + math.sqrt(disc)) / accel_mps2, limit_s)
