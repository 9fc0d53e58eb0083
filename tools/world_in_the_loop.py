"""WorldInTheLoop: wind, sensors and the estimator between the simulator and the controller, for benchmarks.

An Observer for tools.closed_loop.track: before each control update it advances the
wind and sets it on the simulator, samples the sensors from the true state, runs the
estimator on them and returns the estimate (as a QuadState) for the controller to fly on. It
keeps the estimator's position error against the truth (RMS and maximum). Seeded: the wind
and the sensors draw from children of one Generator.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.estimator import Estimator
from sim.environment import Wind
from sim.quadrotor import QuadrotorSim, QuadState, VehicleParams
from sim.sensors import SensorSuite
from sim.vec3 import Vec3

BOOT_POS_STD_M, BOOT_VEL_STD_MPS = 0.2, 0.1
"""The vehicle boots hovering at its known start."""


class WorldInTheLoop:
    def __init__(self, vehicle: VehicleParams, start_ned_m: Vec3, seed: int, wind_mps: float = 0.0,
                 wind_from_deg: float = 0.0, turbulence_mps: float = 0.0, noise_scale: float = 1.0) -> None:
        wind_rng, sensor_rng = np.random.default_rng(seed).spawn(2)
        self.wind = Wind(wind_rng)
        self.wind.set_steady(wind_mps, wind_from_deg)
        self.wind.set_turbulence(turbulence_mps)
        self.sensors = SensorSuite(vehicle.sensors, vehicle.gravity_mps2, sensor_rng, noise_scale)
        self.estimator = Estimator(vehicle.gravity_mps2)
        self.estimator.reset(start_ned_m, pos_std_m=BOOT_POS_STD_M, vel_std_mps=BOOT_VEL_STD_MPS)
        self._flown: QuadState | None = None
        self._squared, self._samples, self.max_error_m = 0.0, 0, 0.0

    @property
    def rms_error_m(self) -> float:
        return math.sqrt(self._squared / self._samples) if self._samples else 0.0

    def observe(self, sim: QuadrotorSim) -> QuadState:
        truth = sim.state
        sensors, estimator = self.sensors, self.estimator
        imu = sensors.update(truth)
        if imu is not None:
            # The gusts change over seconds: a new wind at each IMU sample is plenty.
            self.wind.update(sensors.imu_dt_s)
            sim.set_wind(self.wind.velocity_ned_mps)
        if sensors.baro is not None:
            estimator.fuse_baro(sensors.baro)
        if sensors.heading is not None:
            estimator.fuse_heading(sensors.heading)
        if sensors.gps is not None:
            estimator.fuse_gps(sensors.gps)
        if imu is not None or self._flown is None:
            if imu is not None:
                estimator.update(imu, sensors.imu_dt_s)
            e = estimator.estimate
            self._flown = QuadState(truth.time_us, e.pos_ned_m, e.vel_ned_mps, e.acc_ned_mps2, e.q_wxyz,
                                    e.rate_frd_radps, truth.rotor_cmd)
        error = math.dist(self._flown.pos_ned_m, truth.pos_ned_m)
        self._squared += error * error
        self._samples += 1
        self.max_error_m = max(self.max_error_m, error)
        return self._flown
