"""IMU: gyroscope and accelerometer with white noise, a turn-on bias and a bias random walk.

The accelerometer measures specific force in the body frame, R^T (a - g) with g = (0, 0, g)
NED: a vehicle at rest reads (0, 0, -g). noise_scale multiplies every noise and bias term; 0
gives the truth exactly.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from sim.frames import quat_rotate_inverse
from sim.noise import normal_rows
from sim.sensors.spec import ImuSpec
from sim.vec3 import Vec3

if TYPE_CHECKING:
    from sim.quadrotor.simulator import QuadState



class ImuSample(NamedTuple):
    """One IMU sample at time_us: body rates (FRD rad/s) and specific force (FRD m/s^2)."""

    time_us: int
    gyro_frd_radps: Vec3
    accel_frd_mps2: Vec3


class Imu:
    def __init__(self, spec: ImuSpec, gravity_mps2: float, rng: np.random.Generator, noise_scale: float = 1.0) -> None:
        self._spec = spec
        self._g = gravity_mps2
        self._rng = rng
        self._noise = normal_rows(rng, 12)
        self._gyro_noise = normal_rows(rng.spawn(1)[0], 3)
        self._gyro_sigma_dt_s, self._gyro_sigma = 0.0, 0.0
        self.noise_scale = noise_scale
        self._sigmas_dt_s, self._sigmas = 0.0, (0.0, 0.0, 0.0, 0.0)
        self.reset()

    @property
    def gyro_bias_frd_radps(self) -> Vec3:
        return self._gyro_bias

    @property
    def accel_bias_frd_mps2(self) -> Vec3:
        return self._accel_bias

    def reset(self) -> None:
        """Draw new turn-on biases."""
        s, k = self._spec, self.noise_scale
        g, a = self._rng.standard_normal(3), self._rng.standard_normal(3)
        self._gyro_bias: Vec3 = tuple(k * s.gyro_bias_turn_on_radps * float(x) for x in g)  # type: ignore[assignment]
        self._accel_bias: Vec3 = tuple(k * s.accel_bias_turn_on_mps2 * float(x) for x in a)  # type: ignore[assignment]

    def sample(self, truth: QuadState, dt_s: float) -> ImuSample:
        """The sample at truth.time_us, dt_s after the previous one."""
        a = truth.acc_ned_mps2
        specific = quat_rotate_inverse(truth.q_wxyz, (a[0], a[1], a[2] - self._g))
        if self.noise_scale == 0.0:
            return ImuSample(truth.time_us, truth.rate_frd_radps, specific)
        if dt_s != self._sigmas_dt_s:
            self._sigmas_dt_s, self._sigmas = dt_s, self._per_sample_sigmas(dt_s)
        gs, as_, gw, aw = self._sigmas
        n = next(self._noise)
        gb, ab = self._gyro_bias, self._accel_bias
        gb = self._gyro_bias = (gb[0] + gw * n[6], gb[1] + gw * n[7], gb[2] + gw * n[8])
        ab = self._accel_bias = (ab[0] + aw * n[9], ab[1] + aw * n[10], ab[2] + aw * n[11])
        r = truth.rate_frd_radps
        return ImuSample(truth.time_us,
                         (r[0] + gb[0] + gs * n[0], r[1] + gb[1] + gs * n[1], r[2] + gb[2] + gs * n[2]),
                         (specific[0] + ab[0] + as_ * n[3], specific[1] + ab[1] + as_ * n[4],
                          specific[2] + ab[2] + as_ * n[5]))

    def gyro(self, truth: QuadState, dt_s: float) -> Vec3:
        """The gyro alone, read every dt_s (the physics step) for the rate loop, as PX4's rate controller
        reads the gyro at its own rate while the estimator takes the slower integrated samples; the
        same bias, its own white noise."""
        r = truth.rate_frd_radps
        if self.noise_scale == 0.0:
            return r
        if dt_s != self._gyro_sigma_dt_s:
            self._gyro_sigma_dt_s = dt_s
            self._gyro_sigma = self.noise_scale * self._spec.gyro_noise_density_radps_rthz / math.sqrt(dt_s)
        n, s, b = next(self._gyro_noise), self._gyro_sigma, self._gyro_bias
        return (r[0] + b[0] + s * n[0], r[1] + b[1] + s * n[1], r[2] + b[2] + s * n[2])

    def _per_sample_sigmas(self, dt_s: float) -> tuple[float, float, float, float]:
        """White noise (density / sqrt(dt)) and bias-walk steps (density * sqrt(dt)), gyro and accelerometer."""
        s, k = self._spec, self.noise_scale
        root_rate, walk = 1.0 / math.sqrt(dt_s), math.sqrt(dt_s)
        return (k * s.gyro_noise_density_radps_rthz * root_rate, k * s.accel_noise_density_mps2_rthz * root_rate,
                k * s.gyro_bias_walk_radps_rts * walk, k * s.accel_bias_walk_mps2_rts * walk)
