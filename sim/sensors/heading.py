"""Heading source (a calibrated magnetometer's or a vision system's yaw): true yaw plus white noise."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from sim.frames import quat_yaw
from sim.noise import normal_rows
from sim.sensors.spec import HeadingSpec

if TYPE_CHECKING:
    from sim.quadrotor.simulator import QuadState


class HeadingSample(NamedTuple):
    time_us: int
    yaw_rad: float
    """In (-pi, pi]."""


class Heading:
    def __init__(self, spec: HeadingSpec, rng: np.random.Generator, noise_scale: float = 1.0) -> None:
        self._spec = spec
        self._noise = normal_rows(rng, 1)
        self.noise_scale = noise_scale

    @property
    def period_us(self) -> int:
        return round(1e6 / self._spec.rate_hz)

    def reset(self) -> None:
        """Stateless: nothing to forget."""

    def sample(self, truth: QuadState) -> HeadingSample:
        yaw = quat_yaw(truth.q_wxyz)
        if self.noise_scale == 0.0:
            return HeadingSample(truth.time_us, yaw)
        noisy = yaw + self.noise_scale * self._spec.noise_rad * next(self._noise)[0]
        return HeadingSample(truth.time_us, math.atan2(math.sin(noisy), math.cos(noisy)))
