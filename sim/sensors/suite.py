"""SensorSuite: a vehicle's IMU, barometer, heading source and GPS, sampled on the truth's simulated time.

Call `update(truth)` once per physics step: it returns the IMU sample when one is due (every
1 / imu_rate_hz, None otherwise) and sets `baro`, `heading` and `gps` to the samples that
became available at this step (None otherwise). The IMU rate defaults to IMU_RATE_HZ, as
PX4 integrates its gyro and accelerometer into samples at IMU_INTEG_RATE (200 Hz) rather than
passing on each raw reading: the estimator costs tens of microseconds per sample here. Each
sensor draws from its own child of the injected Generator, so one sensor's schedule never
shifts another's noise. noise_scale (TH_SENS_NOISE) multiplies every noise and bias figure; 0
gives outputs equal to the truth, bit for bit.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from sim.sensors.baro import Baro, BaroSample
from sim.sensors.gps import Gps, GpsSample
from sim.sensors.heading import Heading, HeadingSample
from sim.sensors.imu import Imu, ImuSample
from sim.sensors.spec import SensorSpecs

if TYPE_CHECKING:
    from sim.quadrotor.simulator import QuadState


IMU_RATE_HZ = 250
"""An even divisor of the 500 Hz physics, near PX4's IMU_INTEG_RATE."""


class SensorSuite:
    def __init__(self, specs: SensorSpecs, gravity_mps2: float, rng: np.random.Generator,
                 noise_scale: float = 1.0, imu_rate_hz: float = IMU_RATE_HZ) -> None:
        _check_noise_scale(noise_scale)
        if not (math.isfinite(imu_rate_hz) and imu_rate_hz > 0.0):
            raise ValueError(f"IMU rate must be a positive number of Hz, got {imu_rate_hz}")
        self.imu_period_us = round(1e6 / imu_rate_hz)
        self.imu_dt_s = self.imu_period_us * 1e-6
        imu_rng, baro_rng, heading_rng, gps_rng = rng.spawn(4)
        self.imu = Imu(specs.imu, gravity_mps2, imu_rng, noise_scale)
        self.barometer = Baro(specs.baro, baro_rng, noise_scale)
        self.heading_source = Heading(specs.heading, heading_rng, noise_scale)
        self.receiver = Gps(specs.gps, gps_rng, noise_scale)
        self.reset()

    def set_noise_scale(self, noise_scale: float) -> None:
        """TH_SENS_NOISE at run time: every sensor's noise and bias figures from the next sample."""
        _check_noise_scale(noise_scale)
        for sensor in (self.imu, self.barometer, self.heading_source, self.receiver):
            sensor.noise_scale = noise_scale

    def reset(self) -> None:
        for sensor in (self.imu, self.barometer, self.heading_source, self.receiver):
            sensor.reset()
        self._next_imu_us = self._next_baro_us = self._next_heading_us = self._next_gps_us = -1
        self._next_event_us: float = -1
        """The earliest of the next samples and the next GPS arrival: the steps before it return at once."""
        self.baro: BaroSample | None = None
        self.heading: HeadingSample | None = None
        self.gps: GpsSample | None = None

    def update(self, truth: QuadState) -> ImuSample | None:
        now = truth.time_us
        self.baro = self.heading = self.gps = None
        if now < self._next_event_us:
            return None
        if now >= self._next_baro_us:
            self.baro = self.barometer.sample(truth)
            self._next_baro_us = _next_due(self._next_baro_us, now, self.barometer.period_us)
        if now >= self._next_heading_us:
            self.heading = self.heading_source.sample(truth)
            self._next_heading_us = _next_due(self._next_heading_us, now, self.heading_source.period_us)
        if now >= self._next_gps_us:
            self.receiver.measure(truth)
            self._next_gps_us = _next_due(self._next_gps_us, now, self.receiver.period_us)
        self.gps = self.receiver.arrived(now)
        imu = None
        if now >= self._next_imu_us:
            self._next_imu_us = _next_due(self._next_imu_us, now, self.imu_period_us)
            imu = self.imu.sample(truth, self.imu_dt_s)
        self._next_event_us = min(self._next_imu_us, self._next_baro_us, self._next_heading_us, self._next_gps_us,
                                  self.receiver.next_arrival_us)
        return imu


def _check_noise_scale(noise_scale: float) -> None:
    if not (math.isfinite(noise_scale) and noise_scale >= 0.0):
        raise ValueError(f"noise scale must be a finite number >= 0, got {noise_scale}")


def _next_due(due_us: int, now_us: int, period_us: int) -> int:
    """The next due time on the sensor's own schedule (the first sample starts it)."""
    return now_us + period_us if due_us < 0 else max(due_us + period_us, now_us)
