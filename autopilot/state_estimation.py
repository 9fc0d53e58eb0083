"""StateEstimation: the world pushing on the simulator and the vehicle's knowledge of it, per physics step (pure).

    estimation = StateEstimation(vehicle_params, store, sim.state, seed)
    estimation.step(sim)          # before the control update: wind onto the simulator, sensors, fusion
    estimation.estimate           # the estimator's output (autopilot.estimator.Estimate), ESTIMATOR_RATE_HZ
    estimation.control_state      # what the controller flies on: the estimate with this step's gyro rate
    estimation.flown_state        # the estimate as a QuadState, for the commander, navigator, land detector
    estimation.status() ; estimation.gps ; estimation.position_error

Per step, in this order: the sensors sample the truth; on an IMU sample the wind advances by
the IMU period (the gusts change over seconds) and is set on the simulator; whatever baro,
heading and GPS sample arrived is fused; the IMU sample runs the estimator's prediction. The
estimator takes IMU samples at ESTIMATOR_RATE_HZ, as PX4's EKF2 runs at 100 Hz on integrated
IMU samples, while the rate loop reads the gyro every physics step (less the estimated bias),
as PX4's rate controller reads the gyro directly: the estimator is the costly part of a step.
SIM_WIND_* and TH_SENS_NOISE are read whenever the ParamStore's version changes, so a PARAM_SET
takes effect on the next step. The wind and each sensor draw from their
own child of one seeded Generator: the same seed gives the same gusts and noise. The
estimator's position error against the truth is kept for the run's report (the truth itself
never reaches telemetry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.estimator import Estimate, Estimator, EstimatorStatus
from autopilot.estimator.status import new_estimate
from autopilot.params import ParamStore
from sim.environment import Wind, WindSetting
from sim.quadrotor import PHYSICS_DT_US, QuadrotorSim, QuadState, VehicleParams
from sim.sensors import GpsSample, ImuSample, SensorSuite

BOOT_POS_STD_M, BOOT_VEL_STD_MPS = 0.2, 0.1
"""The vehicle boots at rest where it was placed, as PX4 SITL's EKF2 starts from its first GPS fix."""
ESTIMATOR_RATE_HZ = 100
_PHYSICS_DT_S = PHYSICS_DT_US * 1e-6
STATUS_PERIOD_US = 100_000
"""The health is recomputed at most this often: SYS_STATUS (5 Hz) and ESTIMATOR_STATUS (1 Hz) read it,
but a telemetry snapshot is taken on every step that sends anything."""


@dataclass(frozen=True, slots=True)
class PositionError:
    """The estimator's position error against the truth over the run, sampled at each IMU sample (m)."""

    rms_m: float
    max_m: float
    samples: int


class StateEstimation:
    def __init__(self, vehicle: VehicleParams, store: ParamStore, boot: QuadState, seed: int = 0) -> None:
        wind_rng, sensor_rng = np.random.default_rng(seed).spawn(2)
        self._store = store
        self._params_version = -1
        self.wind = Wind(wind_rng)
        self.sensors = SensorSuite(vehicle.sensors, vehicle.gravity_mps2, sensor_rng, store.get("TH_SENS_NOISE"),
                                   imu_rate_hz=ESTIMATOR_RATE_HZ)
        self.estimator = Estimator(vehicle.gravity_mps2)
        self.estimator.reset(boot.pos_ned_m, boot.vel_ned_mps, boot.q_wxyz, boot.time_us,
                             pos_std_m=BOOT_POS_STD_M, vel_std_mps=BOOT_VEL_STD_MPS, from_fix=True)
        self.estimate: Estimate = self.estimator.estimate
        self.control_state: Estimate = self.estimate
        self._gyro_bias = self.estimator.gyro_bias_frd_radps
        self.gps: GpsSample | None = None
        """The latest GPS sample that arrived (GPS_RAW_INT reports it), None before the first."""
        self._rotor_cmd = boot.rotor_cmd
        self._status: EstimatorStatus | None = None
        self._status_us = 0
        self._flown: QuadState | None = None
        self._squared_m2, self._samples, self._max_m = 0.0, 0, 0.0

    @property
    def flown_state(self) -> QuadState:
        """The estimate with QuadState's fields (time and rotor commands as last stepped)."""
        if self._flown is None:
            e = self.estimate
            self._flown = QuadState(e.time_us, e.pos_ned_m, e.vel_ned_mps, e.acc_ned_mps2, e.q_wxyz,
                                    e.rate_frd_radps, self._rotor_cmd)
        return self._flown

    @property
    def wind_setting(self) -> WindSetting:
        """The wind as flown now (SIM_WIND_SPD, SIM_WIND_DIR, SIM_WIND_TURB)."""
        get = self._store.get
        return WindSetting(float(get("SIM_WIND_SPD")), float(get("SIM_WIND_DIR")), float(get("SIM_WIND_TURB")))

    @property
    def position_error(self) -> PositionError:
        rms = math.sqrt(self._squared_m2 / self._samples) if self._samples else 0.0
        return PositionError(rms, self._max_m, self._samples)

    def status(self) -> EstimatorStatus:
        """The estimator's health, at most STATUS_PERIOD_US old."""
        now_us = self.estimate.time_us
        if self._status is None or now_us - self._status_us >= STATUS_PERIOD_US or now_us < self._status_us:
            self._status, self._status_us = self.estimator.status(), now_us
        return self._status

    def step(self, sim: QuadrotorSim) -> None:
        """Sense the truth, push the wind and fuse; call once per physics step before the control update."""
        if self._store.version != self._params_version:
            self._apply_params()
        truth = sim.state
        sensors = self.sensors
        if truth.time_us >= sensors.next_event_us:
            self._fuse(sim, truth, sensors.update(truth))
        g, b, e = sensors.rate_gyro(truth, _PHYSICS_DT_S), self._gyro_bias, self.estimate
        self.control_state = new_estimate((truth.time_us, e.pos_ned_m, e.vel_ned_mps, e.acc_ned_mps2, e.q_wxyz,
                                           (g[0] - b[0], g[1] - b[1], g[2] - b[2])))

    def _fuse(self, sim: QuadrotorSim, truth: QuadState, imu: ImuSample | None) -> None:
        """The steps on which a sample is due (most steps have none: the IMU samples every fifth)."""
        sensors, estimator = self.sensors, self.estimator
        if imu is not None:
            self.wind.update(sensors.imu_dt_s)
            sim.set_wind(self.wind.velocity_ned_mps)
        if sensors.baro is not None:
            estimator.fuse_baro(sensors.baro)
        if sensors.heading is not None:
            estimator.fuse_heading(sensors.heading)
        if sensors.gps is not None:
            estimator.fuse_gps(sensors.gps)
            self.gps = sensors.gps
        if imu is not None:
            self._predict(imu, truth)
        self._gyro_bias = estimator.gyro_bias_frd_radps

    def _predict(self, imu: ImuSample, truth: QuadState) -> None:
        estimator = self.estimator
        estimator.update(imu, self.sensors.imu_dt_s)
        self.estimate = estimator.estimate
        self._rotor_cmd = truth.rotor_cmd
        self._flown = None
        error_m = math.dist(self.estimate.pos_ned_m, truth.pos_ned_m)
        self._squared_m2 += error_m * error_m
        self._samples += 1
        self._max_m = max(self._max_m, error_m)

    def _apply_params(self) -> None:
        """The table has range-checked every value, so the setters cannot refuse them."""
        self._params_version = self._store.version
        get = self._store.get
        self.wind.set_steady(get("SIM_WIND_SPD"), get("SIM_WIND_DIR"), get("SIM_WIND_DIR_Z"))
        self.wind.set_turbulence(get("SIM_WIND_TURB"), get("TH_WIND_TURB_L"))
        self.sensors.set_noise_scale(get("TH_SENS_NOISE"))
