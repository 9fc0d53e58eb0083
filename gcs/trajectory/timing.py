"""Speed profiles along arc length: the trapezoid (triangular when the path is too short), a curvature-limited
grid profile, and the uniform time scaling that makes any profile respect the limits."""

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np


class SpeedProfile(Protocol):
    """Motion along arc length: s (m), s-dot (m/s), s-ddot (m/s^2) as functions of time over [0, duration_s]."""

    @property
    def duration_s(self) -> float: ...

    def evaluate(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass(frozen=True, slots=True)
class TrapezoidProfile:
    """Rest-to-rest motion over `length_m`: accelerate at `accel_mps2` to `cruise_mps`, cruise, brake."""

    length_m: float
    cruise_mps: float
    accel_mps2: float

    @staticmethod
    def fastest(length_m: float, vmax_mps: float, amax_mps2: float) -> "TrapezoidProfile":
        """The shortest-time profile under |s-dot| <= vmax and |s-ddot| <= amax; triangular if vmax is not reached."""
        if not (vmax_mps > 0.0 and amax_mps2 > 0.0 and length_m >= 0.0):
            raise ValueError(f"profile needs vmax > 0, amax > 0, length >= 0, got {vmax_mps}, {amax_mps2}, {length_m}")
        return TrapezoidProfile(length_m, min(vmax_mps, math.sqrt(length_m * amax_mps2)), amax_mps2)

    @property
    def ramp_s(self) -> float:
        return self.cruise_mps / self.accel_mps2

    @property
    def duration_s(self) -> float:
        if self.cruise_mps == 0.0:
            return 0.0
        return self.length_m / self.cruise_mps + self.ramp_s

    def evaluate(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s (m), speed s-dot (m/s) and s-ddot (m/s^2) at times t (clipped to [0, duration])."""
        t = np.clip(np.asarray(t_s, dtype=float), 0.0, self.duration_s)
        ramp_s, total_s, a, v = self.ramp_s, self.duration_s, self.accel_mps2, self.cruise_mps
        braking = total_s - ramp_s
        speed = np.where(t < ramp_s, a * t, np.where(t <= braking, v, a * (total_s - t)))
        accel = np.where(t < ramp_s, a, np.where(t <= braking, 0.0, -a))
        # s during braking is measured back from the end, so the profile ends exactly at length_m.
        s = np.where(
            t < ramp_s,
            0.5 * a * t * t,
            np.where(
                t <= braking, 0.5 * a * ramp_s * ramp_s + v * (t - ramp_s), self.length_m - 0.5 * a * (total_s - t) ** 2
            ),
        )
        return s, speed, accel


def time_scale(speed_mps: float, accel_mps2: float, vmax_mps: float, amax_mps2: float) -> float:
    """The factor >= 1 that stretches time so speeds (divided by it) and accelerations (by its square) fit."""
    return max(1.0, speed_mps / vmax_mps, math.sqrt(accel_mps2 / amax_mps2))


LATERAL_SHARE = 0.7  # of a_max spent on turning in a curve
TANGENTIAL_SHARE = math.sqrt(1.0 - LATERAL_SHARE**2)  # of a_max left for speeding up and braking there
_GRID_SPACING_M = 0.02


@dataclass(frozen=True, slots=True)
class GridProfile:
    """Speeds `speed_mps` at arc lengths `s_m` (a grid), constant s-ddot between grid points, at times `t_s`."""

    s_m: np.ndarray
    speed_mps: np.ndarray
    t_s: np.ndarray

    @staticmethod
    def under_limits(s_m: np.ndarray, speed_limit_mps: np.ndarray, accel_mps2: float) -> "GridProfile":
        """The fastest rest-to-rest profile under a speed limit per grid point and |s-ddot| <= accel_mps2.

        Forward pass (speed up from rest), backward pass (brake to rest), the lower of the two.
        """
        step_m = np.diff(s_m).tolist()
        limit = speed_limit_mps.astype(float).tolist()
        limit[0] = limit[-1] = 0.0
        for i in range(1, len(limit)):
            limit[i] = min(limit[i], math.sqrt(limit[i - 1] ** 2 + 2.0 * accel_mps2 * step_m[i - 1]))
        for i in range(len(limit) - 2, -1, -1):
            limit[i] = min(limit[i], math.sqrt(limit[i + 1] ** 2 + 2.0 * accel_mps2 * step_m[i]))
        speed = np.array(limit)
        mean = speed[:-1] + speed[1:]
        dt = np.divide(2.0 * np.diff(s_m), mean, out=np.zeros_like(mean), where=mean > 0.0)
        return GridProfile(s_m, speed, np.concatenate([[0.0], np.cumsum(dt)]))

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])

    def evaluate(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s (m), speed s-dot (m/s) and s-ddot (m/s^2) at times t (clipped to [0, duration])."""
        t = np.clip(np.asarray(t_s, dtype=float), 0.0, self.duration_s)
        i = np.clip(np.searchsorted(self.t_s, t, side="right") - 1, 0, len(self.t_s) - 2)
        step_m = self.s_m[i + 1] - self.s_m[i]
        v0, v1 = self.speed_mps[i], self.speed_mps[i + 1]
        accel = np.divide(v1 * v1 - v0 * v0, 2.0 * step_m, out=np.zeros_like(step_m), where=step_m > 0.0)
        tau = t - self.t_s[i]
        return self.s_m[i] + v0 * tau + 0.5 * accel * tau * tau, v0 + accel * tau, accel


def curve_speed_limit(curvature_1pm: np.ndarray, vmax_mps: float, amax_mps2: float) -> np.ndarray:
    """Speed (m/s) at which the lateral acceleration v^2 * curvature uses LATERAL_SHARE of amax, capped at vmax."""
    lateral_mps2 = LATERAL_SHARE * amax_mps2
    with np.errstate(divide="ignore"):
        return np.minimum(vmax_mps, np.sqrt(lateral_mps2 / np.maximum(curvature_1pm, 0.0)))


def arc_grid_m(length_m: float) -> np.ndarray:
    """The arc-length grid (m) a GridProfile is built on."""
    return np.linspace(0.0, length_m, max(2, math.ceil(length_m / _GRID_SPACING_M) + 1))

