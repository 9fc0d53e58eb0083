"""Estimator: the attitude filter and the position Kalman filter, wired as the vehicle calls them.

    estimator = Estimator(vehicle.gravity_mps2)
    estimator.reset(pos_ned_m, vel_ned_mps, q_wxyz, time_us)     # at boot (a wrong guess converges)
    estimator.update(imu, dt_s)                                   # every IMU sample (the physics rate)
    estimator.fuse_gps(sample) ; fuse_baro(sample) ; fuse_heading(sample)   # when a sample arrives
    estimator.estimate -> Estimate     # pos_ned_m, vel_ned_mps, acc_ned_mps2, q_wxyz, rate_frd_radps
    estimator.status() -> EstimatorStatus   # flags, test ratios, accuracies, counters

Innovation checks are chi-square tests on the normalised innovation squared at GATE_PROBABILITY
(GPS position and velocity 3 degrees of freedom each, baro 1); a rejected sample changes
nothing and is counted. A GPS position rejected for longer than GPS_RESET_AFTER_S resets the
position and the velocity to the GPS (PX4 EKF2's reset after a long rejection: a position
reset alone keeps the velocity that ran the estimate away, as after a crash), so a real jump
is followed eventually while a glitch is not. Without GPS for GPS_TIMEOUT_S the filter is dead reckoning
on the accelerometer; its horizontal position and velocity stay valid for DEAD_RECKON_LIMIT_S
(PX4 EKF2_NOAID_TOUT, 5 s) and while their standard deviation is below
POS_ACCURACY_LIMIT_M.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass

import numpy as np

from autopilot.estimator.attitude import AttitudeFilter, AttitudeGains
from autopilot.estimator.kalman import Fusion, KalmanNoise, PositionKalman
from autopilot.estimator.status import Estimate, EstimatorFlags, EstimatorStatus, new_estimate
from sim.frames import QUAT_IDENTITY
from sim.sensors import FIX_TYPE_3D, BaroSample, GpsSample, HeadingSample, ImuSample
from sim.vec3 import Vec3

Quat = tuple[float, float, float, float]

GATE_PROBABILITY = 0.9999
CHI2_GATE_3DOF = 21.108
"""The chi-square quantile at GATE_PROBABILITY for 3 degrees of freedom (scipy.stats.chi2.ppf(0.9999, 3))."""
CHI2_GATE_1DOF = 15.137
DV_HISTORY_LENGTH = 256
GPS_VERTICAL_VEL_VAR_RATIO = 1.5 ** 2
"""A receiver's vertical velocity is worse than its horizontal: EKF2 fuses it with 1.5 times the reported
speed accuracy (gps_control.cpp)."""
GPS_TIMEOUT_S = 0.5
GPS_RESET_AFTER_S = 5.0
DEAD_RECKON_LIMIT_S = 5.0
POS_ACCURACY_LIMIT_M = 5.0
BARO_TIMEOUT_S = 0.5
TILT_WINDOW_S = 1.0
"""The window over which the IMU's and the GPS's velocity changes are compared to correct the tilt:
long enough that the GPS velocity noise is small against g times it."""


@dataclass(frozen=True, slots=True)
class EstimatorConfig:
    """Noise floors on what the sensors report (PX4 EKF2_GPS_P_NOISE / _V_NOISE / EKF2_BARO_NOISE
    play this part), the Kalman filter's process noise and the attitude filter's gains."""

    gps_pos_noise_min_m: float = 0.1
    gps_vel_noise_min_mps: float = 0.05
    baro_noise_m: float = 0.3
    kalman: KalmanNoise = KalmanNoise()
    attitude: AttitudeGains = AttitudeGains()


class Estimator:
    def __init__(self, gravity_mps2: float, config: EstimatorConfig = EstimatorConfig()) -> None:
        self._config = config
        self._g = gravity_mps2
        self._attitude = AttitudeFilter(gravity_mps2, config.attitude)
        self._kalman = PositionKalman(gravity_mps2, config.kalman)
        self.reset((0.0, 0.0, 0.0))

    def reset(self, pos_ned_m: Vec3, vel_ned_mps: Vec3 = (0.0, 0.0, 0.0), q_wxyz: Quat = QUAT_IDENTITY,
              time_us: int = 0, pos_std_m: float | None = None, vel_std_mps: float | None = None,
              from_fix: bool = False) -> None:
        """Start from this guess; its standard deviations default to EstimatorConfig.kalman's initial ones
        (10 m, 2 m/s: a guess). A vehicle booting where it knows it is passes smaller ones and `from_fix`:
        the guess is a GPS and baro fix of time_us (PX4 SITL's EKF2 starts from its first fix), so the
        position is valid from the start rather than from the first sample fused a fifth of a second later."""
        self._attitude.reset(q_wxyz)
        self._kalman.reset(pos_ned_m, vel_ned_mps, time_us, pos_std_m, vel_std_mps)
        self._time_us = time_us
        # The specific force integrated in NED since reset, at each IMU sample, and at each GPS sample's time.
        self._dv_sum = (0.0, 0.0, 0.0)
        self._dv_history: collections.deque[tuple[int, Vec3]] = collections.deque(maxlen=DV_HISTORY_LENGTH)
        self._gps_windows: collections.deque[tuple[int, Vec3, Vec3]] = collections.deque()
        self._last_gps_fused_us: int | None = time_us if from_fix else None
        self._last_baro_us: int | None = time_us if from_fix else None
        self._last_heading_us: int | None = None
        self._pos_failing_since_us: int | None = None
        self._ratios = {"vel": 0.0, "pos": 0.0, "baro": 0.0}
        self._glitch = False
        self._counts = {name: [0, 0] for name in ("pos", "vel", "baro")}
        """Per measurement: [rejected, fused]."""
        self._resets = 0

    @property
    def estimate(self) -> Estimate:
        k, a = self._kalman, self._attitude
        return new_estimate((self._time_us, k.pos_ned_m, k.vel_ned_mps, k.acc_ned_mps2, a.q_wxyz, a.rate_frd_radps))

    @property
    def covariance(self) -> np.ndarray:
        """The Kalman filter's 10 x 10 covariance: position, velocity, accelerometer bias, baro bias."""
        return self._kalman.covariance

    @property
    def gyro_bias_frd_radps(self) -> Vec3:
        return self._attitude.gyro_bias_frd_radps

    def update(self, imu: ImuSample, dt_s: float) -> None:
        """One IMU sample, dt_s after the previous one."""
        now_us = self._time_us = imu.time_us
        accel = imu.accel_frd_mps2
        attitude, k = self._attitude, self._kalman
        attitude.update(imu.gyro_frd_radps, accel, dt_s, self._gps_timed_out())
        k.predict(attitude.q_wxyz, accel, dt_s, now_us)
        # The specific force as this attitude rotates it, without the Kalman filter's acceleration error: the tilt
        # correction compares it with the GPS, and the error state would otherwise hide the tilt it is there to find.
        a, b, s, g = k.acc_ned_mps2, k.accel_error_ned_mps2, self._dv_sum, self._g
        dv = self._dv_sum = (s[0] + (a[0] + b[0]) * dt_s, s[1] + (a[1] + b[1]) * dt_s, s[2] + (a[2] + b[2] - g) * dt_s)
        self._dv_history.append((now_us, dv))

    def fuse_gps(self, sample: GpsSample) -> None:
        if sample.fix_type < FIX_TYPE_3D:
            return
        c = self._config
        p_past, v_past = self._kalman.past_state(sample.time_us)
        h_var = max(sample.eph_m, c.gps_pos_noise_min_m) ** 2
        v_var = max(sample.epv_m, c.gps_pos_noise_min_m) ** 2
        pos = self._kalman.fuse_position(_difference(sample.pos_ned_m, p_past), h_var, v_var, CHI2_GATE_3DOF)
        s_var = max(sample.speed_accuracy_mps, c.gps_vel_noise_min_mps) ** 2
        vs_var = s_var * GPS_VERTICAL_VEL_VAR_RATIO
        vel = self._kalman.fuse_velocity(_difference(sample.vel_ned_mps, v_past), s_var, vs_var, CHI2_GATE_3DOF)
        if vel.accepted:
            self._correct_tilt(sample)
        self._ratios["pos"], self._ratios["vel"] = pos.test_ratio, vel.test_ratio
        self._count("pos", pos)
        self._count("vel", vel)
        self._glitch = not (pos.accepted and vel.accepted)
        if pos.accepted or vel.accepted:
            self._last_gps_fused_us = self._time_us
        if pos.accepted:
            self._pos_failing_since_us = None
        elif self._pos_failing_since_us is None:
            self._pos_failing_since_us = self._time_us
        elif self._time_us - self._pos_failing_since_us > GPS_RESET_AFTER_S * 1e6:
            h_std, s_std = math.sqrt(h_var), math.sqrt(s_var)
            self._kalman.reset_position_velocity(sample.pos_ned_m, (h_std, h_std, math.sqrt(v_var)),
                                                 sample.vel_ned_mps, (s_std, s_std, math.sqrt(vs_var)))
            self._resets += 1
            self._pos_failing_since_us = None

    def fuse_baro(self, sample: BaroSample) -> None:
        fusion = self._kalman.fuse_baro(sample.height_m, self._config.baro_noise_m ** 2, CHI2_GATE_1DOF)
        self._ratios["baro"] = fusion.test_ratio
        self._count("baro", fusion)
        if fusion.accepted:
            self._last_baro_us = self._time_us

    def fuse_heading(self, sample: HeadingSample) -> None:
        last = self._last_heading_us
        dt_s = 0.0 if last is None else (sample.time_us - last) * 1e-6
        self._last_heading_us = sample.time_us
        if dt_s > 0.0:
            self._attitude.fuse_heading(sample.yaw_rad, dt_s)

    def status(self) -> EstimatorStatus:
        cov = self._kalman.covariance
        horiz_std = math.sqrt(max(cov[0, 0], cov[1, 1]))
        vert_std = math.sqrt(cov[2, 2])
        vel_std = math.sqrt(max(cov[3, 3], cov[4, 4], cov[5, 5]))
        flags = EstimatorFlags.ATTITUDE
        dead_reckoning = self._gps_timed_out()
        if self._horizontal_valid(horiz_std, dead_reckoning):
            flags |= (EstimatorFlags.VELOCITY_HORIZ | EstimatorFlags.POS_HORIZ_REL | EstimatorFlags.POS_HORIZ_ABS
                      | EstimatorFlags.PRED_POS_HORIZ_REL | EstimatorFlags.PRED_POS_HORIZ_ABS)
        if self._recent(self._last_baro_us, BARO_TIMEOUT_S):
            flags |= EstimatorFlags.VELOCITY_VERT | EstimatorFlags.POS_VERT_ABS
        if self._glitch:
            flags |= EstimatorFlags.GPS_GLITCH
        c = self._counts
        return EstimatorStatus(flags, self._ratios["vel"], self._ratios["pos"], self._ratios["baro"], horiz_std,
                               vert_std, vel_std, dead_reckoning, c["pos"][1], c["pos"][0], c["vel"][1],
                               c["vel"][0], c["baro"][1], c["baro"][0], self._resets)

    def _horizontal_valid(self, horiz_std: float, dead_reckoning: bool) -> bool:
        if self._last_gps_fused_us is None or horiz_std > POS_ACCURACY_LIMIT_M:
            return False
        return not dead_reckoning or self._recent(self._last_gps_fused_us, DEAD_RECKON_LIMIT_S)

    def _gps_timed_out(self) -> bool:
        return not self._recent(self._last_gps_fused_us, GPS_TIMEOUT_S)

    def _recent(self, then_us: int | None, limit_s: float) -> bool:
        return then_us is not None and self._time_us - then_us <= limit_s * 1e6

    def _count(self, name: str, fusion: Fusion) -> None:
        self._counts[name][fusion.accepted] += 1

    def _correct_tilt(self, sample: GpsSample) -> None:
        """Compare the velocity change over the last TILT_WINDOW_S by the GPS with the IMU's over the same span."""
        dv_then = self._dv_sum_at(sample.time_us)
        if dv_then is None:
            return
        windows = self._gps_windows
        windows.append((sample.time_us, sample.vel_ned_mps, dv_then))
        while len(windows) > 1 and windows[1][0] <= sample.time_us - TILT_WINDOW_S * 1e6:
            windows.popleft()
        t0, v0, s0 = windows[0]
        if sample.time_us - t0 < TILT_WINDOW_S * 1e6:
            return
        dt_s = (sample.time_us - t0) * 1e-6
        v1, s1 = sample.vel_ned_mps, dv_then
        self._attitude.correct_tilt_ned((s1[0] - s0[0], s1[1] - s0[1], s1[2] - s0[2]),
                                        (v1[0] - v0[0], v1[1] - v0[1], v1[2] - v0[2] - self._g * dt_s))

    def _dv_sum_at(self, time_us: int) -> Vec3 | None:
        for t, dv in reversed(self._dv_history):
            if t <= time_us:
                return dv
        return None


def _difference(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])
