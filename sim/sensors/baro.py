"""Barometer: height above the origin (m, up) with white noise and a random-walk drift."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from sim.noise import normal_rows
from sim.sensors.spec import BaroSpec

if TYPE_CHECKING:
    from sim.quadrotor.simulator import QuadState


class BaroSample(NamedTuple):
    time_us: int
    height_m: float


class Baro:
    def __init__(self, spec: BaroSpec, rng: np.random.Generator, noise_scale: float = 1.0) -> None:
        self._spec = spec
        self._noise = normal_rows(rng, 2)
        self.noise_scale = noise_scale
        self.reset()

    @property
    def period_us(self) -> int:
        return round(1e6 / self._spec.rate_hz)

    @property
    def drift_m(self) -> float:
        return self._drift_m

    def reset(self) -> None:
        self._drift_m = 0.0

    def sample(self, truth: QuadState) -> BaroSample:
        """The sample at truth.time_us, one period after the previous one."""
        height_m = -truth.pos_ned_m[2]
        if self.noise_scale == 0.0:
            return BaroSample(truth.time_us, height_m)
        n = next(self._noise)
        k, s = self.noise_scale, self._spec
        self._drift_m += k * s.drift_m_rts * math.sqrt(1.0 / s.rate_hz) * n[1]
        return BaroSample(truth.time_us, height_m + self._drift_m + k * s.noise_m * n[0])
