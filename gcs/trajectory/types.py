"""The timed trajectory handed to the mission encoder, the plan files and the flight."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Trajectory:
    """Samples of a trajectory in ENU: times in s (N,), position m, velocity m/s, acceleration m/s^2 (N, 3).

    Consecutive samples are at most 0.02 s apart; the first is at rest at the start, the last at rest at the goal.
    """

    t_s: np.ndarray
    pos_enu_m: np.ndarray
    vel_enu_mps: np.ndarray
    acc_enu_mps2: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])

    @property
    def max_speed_mps(self) -> float:
        return float(np.linalg.norm(self.vel_enu_mps, axis=1).max())

    @property
    def max_acceleration_mps2(self) -> float:
        return float(np.linalg.norm(self.acc_enu_mps2, axis=1).max())

    @property
    def length_m(self) -> float:
        return float(np.linalg.norm(np.diff(self.pos_enu_m, axis=0), axis=1).sum())
