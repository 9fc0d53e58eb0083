"""SensorSuite: a vehicle's IMU, barometer, heading source and GPS, sampled on the truth's simulated time.

Call `update(truth)` once per physics step: it returns the IMU sample when one is due (every
1 / imu_rate_hz, None otherwise) and sets `baro`, `heading` and `gps` to the samples that
became available at this step (None otherwise). Nothing is due before `next_event_us`: a caller
may skip the steps before it (`baro`, `heading` and `gps` then keep what the last update set).
The IMU rate defaults to IMU_RATE_HZ, as PX4 integrates its gyro and accelerometer into
samples at IMU_INTEG_RATE (200 Hz) rather than passing on each raw reading: the estimator
costs microseconds per sample here. Each sensor draws from its own child of the injected
Generator, so one sensor's schedule never shifts another's noise. noise_scale (TH_SENS_NOISE)
multiplies every noise and bias figure; 0 gives outputs equal to the truth, bit for bit.

Injected faults (sim/sensors/fault.py) act on what each sensor delivers: `set_fault(name,
fault)` for "gyro", "accel", "baro" and "gps" (OFF, STUCK; the GPS also WRONG). An IMU whose
gyro or accelerometer is OFF delivers no sample to the estimator; a STUCK one repeats that part
of its last good sample. The rate loop's gyro (`rate_gyro`) repeats its last good reading while
the gyro is OFF or STUCK, as a rate controller left with the last published rate.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.sensors.baro import Baro, BaroSample
from sim.sensors.fault import Fault, FaultFilter
from sim.sensors.gps import Gps, GpsSample
from sim.sensors.heading import Heading, HeadingSample
from sim.sensors.imu import Imu, ImuSample
from sim.sensors.spec import SensorSpecs
from sim.vec3 import Vec3

if TYPE_CHECKING:
    from sim.quadrotor.simulator import QuadState


IMU_RATE_HZ = 250
"""An even divisor of the 500 Hz physics, near PX4's IMU_INTEG_RATE."""
FAULTY_SENSORS = ("gyro", "accel", "baro", "gps")
GPS_WRONG_OFFSET_NED_M: Vec3 = (111_195.0, 75_800.0, -100.0)
"""PX4's wrong GPS: latitude and longitude one degree more (111.2 km north; 75.8 km east at PX4's home,
47.4 degrees north) and 100 m higher."""
GPS_WRONG_OFFSET_NED_MPS: Vec3 = (5.0, -8.0, 2.0)
"""PX4's wrong GPS velocity offsets (north +5, east -8, down +2 m/s)."""
_FAULT_OK = Fault.OK
"""Read every physics step: a module global is one lookup, an enum member two."""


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
        self._faults: dict[str, FaultFilter[Any]] = {name: FaultFilter() for name in FAULTY_SENSORS}
        self._gyro_fault, self._accel_fault = self._faults["gyro"], self._faults["accel"]
        self._good_gyro: Vec3 | None = None
        self.reset()

    def set_fault(self, name: str, fault: Fault) -> None:
        """An injected fault of one sensor ("gyro", "accel", "baro", "gps"); Fault.OK restores it.
        ValueError for another name, or WRONG for a sensor other than the GPS."""
        if name not in self._faults or (fault is Fault.WRONG and name != "gps"):
            raise ValueError(f"no {fault.value} fault for sensor {name!r}")
        self._faults[name].fault = fault

    def fault(self, name: str) -> Fault:
        return self._faults[name].fault

    def set_noise_scale(self, noise_scale: float) -> None:
        """TH_SENS_NOISE at run time: every sensor's noise and bias figures from the next sample."""
        _check_noise_scale(noise_scale)
        for sensor in (self.imu, self.barometer, self.heading_source, self.receiver):
            sensor.noise_scale = noise_scale

    def reset(self) -> None:
        for sensor in (self.imu, self.barometer, self.heading_source, self.receiver):
            sensor.reset()
        for fault in self._faults.values():
            fault.reset()
        self._next_imu_us = self._next_baro_us = self._next_heading_us = self._next_gps_us = -1
        self.next_event_us: float = -1
        """The earliest of the next samples and the next GPS arrival: the steps before it return at once."""
        self.baro: BaroSample | None = None
        self.heading: HeadingSample | None = None
        self.gps: GpsSample | None = None

    def rate_gyro(self, truth: QuadState, dt_s: float) -> Vec3:
        """The gyro the rate loop reads every physics step (Imu.gyro), or its last good reading while failed."""
        if self._gyro_fault.fault is _FAULT_OK or self._good_gyro is None:
            self._good_gyro = self.imu.gyro(truth, dt_s)
        return self._good_gyro

    def update(self, truth: QuadState) -> ImuSample | None:
        now = truth.time_us
        self.baro = self.heading = self.gps = None
        if now < self.next_event_us:
            return None
        if now >= self._next_baro_us:
            self.baro = self._faults["baro"].pass_on(self.barometer.sample(truth))
            self._next_baro_us = _next_due(self._next_baro_us, now, self.barometer.period_us)
        if now >= self._next_heading_us:
            self.heading = self.heading_source.sample(truth)
            self._next_heading_us = _next_due(self._next_heading_us, now, self.heading_source.period_us)
        receiver = self.receiver
        if now >= self._next_gps_us:
            receiver.measure(truth)
            self._next_gps_us = _next_due(self._next_gps_us, now, receiver.period_us)
        if now >= receiver.next_arrival_us:
            self.gps = self._gps_faulted(receiver.arrived(now))
        imu = None
        if now >= self._next_imu_us:
            self._next_imu_us = _next_due(self._next_imu_us, now, self.imu_period_us)
            imu = self._imu_faulted(self.imu.sample(truth, self.imu_dt_s))
        self.next_event_us = min(self._next_imu_us, self._next_baro_us, self._next_heading_us, self._next_gps_us,
                                 self.receiver.next_arrival_us)
        return imu

    def _gps_faulted(self, sample: GpsSample | None) -> GpsSample | None:
        gps = self._faults["gps"]
        if sample is None or gps.fault is not Fault.WRONG:
            return gps.pass_on(sample)
        p, v, dp, dv = sample.pos_ned_m, sample.vel_ned_mps, GPS_WRONG_OFFSET_NED_M, GPS_WRONG_OFFSET_NED_MPS
        return dataclasses.replace(sample, pos_ned_m=(p[0] + dp[0], p[1] + dp[1], p[2] + dp[2]),
                                   vel_ned_mps=(v[0] + dv[0], v[1] + dv[1], v[2] + dv[2]))

    def _imu_faulted(self, sample: ImuSample) -> ImuSample | None:
        gyro_fault, accel_fault = self._gyro_fault, self._accel_fault
        if gyro_fault.fault is _FAULT_OK and accel_fault.fault is _FAULT_OK:
            gyro_fault.pass_on(sample)
            return accel_fault.pass_on(sample)
        gyro = gyro_fault.pass_on(sample)
        accel = accel_fault.pass_on(sample)
        if gyro is None or accel is None:
            return None
        return ImuSample(sample.time_us, gyro.gyro_frd_radps, accel.accel_frd_mps2)


def _check_noise_scale(noise_scale: float) -> None:
    if not (math.isfinite(noise_scale) and noise_scale >= 0.0):
        raise ValueError(f"noise scale must be a finite number >= 0, got {noise_scale}")


def _next_due(due_us: int, now_us: int, period_us: int) -> int:
    """The next due time on the sensor's own schedule (the first sample starts it)."""
    return now_us + period_us if due_us < 0 else max(due_us + period_us, now_us)
