"""The trapezoidal speed profile along arc length (triangular when the path is too short) and time scaling."""

import math
from dataclasses import dataclass

import numpy as np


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
            np.where(t <= braking, 0.5 * a * ramp_s * ramp_s + v * (t - ramp_s), self.length_m - 0.5 * a * (total_s - t) ** 2),
        )
        return s, speed, accel


def time_scale(speed_mps: float, accel_mps2: float, vmax_mps: float, amax_mps2: float) -> float:
    """The factor >= 1 that stretches time so speeds (divided by it) and accelerations (by its square) fit."""
    return max(1.0, speed_mps / vmax_mps, math.sqrt(accel_mps2 / amax_mps2))
