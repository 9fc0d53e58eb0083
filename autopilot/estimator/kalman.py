"""PositionKalman: position, velocity, accelerometer bias and baro bias in one linear Kalman filter.

State (10): position NED (m), velocity NED (m/s), accelerometer bias FRD (m/s^2), baro bias (m).
Prediction uses the accelerometer rotated to NED by the attitude filter's estimate, less its
bias, plus gravity: v' = R (f - b_a) + g. The mean moves at every IMU sample (plain floats);
the covariance moves every `predict_period_s` (10 ms, EKF2's filter rate) with numpy, whose
calls cost microseconds each, since it changes slowly. Measurements are fused with an innovation check: the
normalised innovation squared y^T S^-1 y against a chi-square gate; a rejected measurement
changes nothing and is counted by the caller. Every measurement here observes states directly
(GPS) or as a difference of two (baro), so the fusions use slices of the covariance, not
products with a measurement matrix.

GPS samples arrive late (their time_us is when they were measured), so they are compared with
the state of that time, kept in a short history, and the correction is applied to the present
(as PX4's EKF2 fuses on a delayed horizon, without its replay of the IMU).
"""

from __future__ import annotations

import collections
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.frames import quat_rotate
from sim.vec3 import Vec3

Quat = tuple[float, float, float, float]

STATE_SIZE = 10
P, V, BA, BB = slice(0, 3), slice(3, 6), slice(6, 9), 9
HISTORY_LENGTH = 256
"""Past states kept for late measurements: 1 s at a 250 Hz IMU."""


@dataclass(frozen=True, slots=True)
class KalmanNoise:
    """Process noise densities and initial standard deviations."""

    accel_mps2_rthz: float = 0.2
    """The prediction's acceleration error (PX4 EKF2_ACC_NOISE's part, default 0.35). Below PX4's: more lets
    each GPS and baro sample jolt the velocity (0.5 gave 0.12 m/s of vertical velocity noise at rest, which
    the land detector's 0.25 m/s threshold reads as motion); less and the attitude filter's tilt error,
    which this filter does not estimate, shows (0.1 let the tilt drift past 3 degrees)."""
    accel_bias_walk_mps2_rts: float = 3e-3
    """PX4 EKF2_ACC_B_NOISE."""
    baro_bias_walk_m_rts: float = 0.05
    initial_pos_m: float = 10.0
    initial_vel_mps: float = 2.0
    initial_accel_bias_mps2: float = 0.2
    initial_baro_bias_m: float = 1.0


@dataclass(frozen=True, slots=True)
class Fusion:
    """A measurement's innovation, its test ratio (NIS / gate: 1 is at the gate) and whether it was fused."""

    innovation: tuple[float, ...]
    test_ratio: float
    accepted: bool


class PositionKalman:
    def __init__(self, gravity_mps2: float, noise: KalmanNoise = KalmanNoise(), predict_period_s: float = 0.01) -> None:
        self._g = gravity_mps2
        self._noise = noise
        self._period_s = predict_period_s
        self._f = np.eye(STATE_SIZE)
        self._eye3 = np.eye(3)
        self._diag = np.diag_indices(STATE_SIZE)
        q_rate = np.zeros(STATE_SIZE)
        q_rate[V] = noise.accel_mps2_rthz ** 2
        q_rate[BA] = noise.accel_bias_walk_mps2_rts ** 2
        q_rate[BB] = noise.baro_bias_walk_m_rts ** 2
        self._q_rate = np.diag(q_rate)
        # Position noise from the velocity noise over a step: the continuous model's t^3 / 3 term.
        self._q_pos_cubic = np.diag([noise.accel_mps2_rthz ** 2 / 3.0] * 3 + [0.0] * 7)
        self._q_time_s, self._q_step = 0.0, np.zeros((STATE_SIZE, STATE_SIZE))
        self.reset((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0)

    @property
    def pos_ned_m(self) -> Vec3:
        return self._p

    @property
    def vel_ned_mps(self) -> Vec3:
        return self._v

    @property
    def acc_ned_mps2(self) -> Vec3:
        """The last prediction's acceleration (accelerometer less bias, in NED, plus gravity)."""
        return self._a

    @property
    def accel_bias_frd_mps2(self) -> Vec3:
        return self._ba

    @property
    def baro_bias_m(self) -> float:
        return self._bb

    @property
    def covariance(self) -> np.ndarray:
        """A copy of the 10 x 10 covariance."""
        return self._cov.copy()

    def reset(self, pos_ned_m: Vec3, vel_ned_mps: Vec3, time_us: int, pos_std_m: float | None = None,
              vel_std_mps: float | None = None) -> None:
        """Start again at this state, with these standard deviations (the KalmanNoise initial ones by default)."""
        n = self._noise
        pos_std = n.initial_pos_m if pos_std_m is None else pos_std_m
        vel_std = n.initial_vel_mps if vel_std_mps is None else vel_std_mps
        self._p, self._v = _vec3(pos_ned_m), _vec3(vel_ned_mps)
        self._a: Vec3 = (0.0, 0.0, 0.0)
        self._ba: Vec3 = (0.0, 0.0, 0.0)
        self._bb = 0.0
        self._cov = np.diag([pos_std ** 2] * 3 + [vel_std ** 2] * 3
                            + [n.initial_accel_bias_mps2 ** 2] * 3 + [n.initial_baro_bias_m ** 2])
        self._pending_s = 0.0
        self._offset_p, self._offset_v = np.zeros(3), np.zeros(3)
        self._history: collections.deque[tuple[int, Vec3, Vec3, np.ndarray, np.ndarray]] = collections.deque(
            maxlen=HISTORY_LENGTH)
        self._time_us = time_us

    def reset_position(self, pos_ned_m: Vec3, std_m: Vec3) -> None:
        """Jump the position (and forget its correlations), as EKF2 does after a long GPS rejection."""
        delta = np.array(pos_ned_m) - np.array(self._p)
        self._p = _vec3(pos_ned_m)
        self._offset_p = self._offset_p + delta
        self._cov[P, :] = 0.0
        self._cov[:, P] = 0.0
        self._cov[P, P] = np.diag(np.square(std_m))

    def predict(self, q_wxyz: Quat, accel_frd_mps2: Vec3, dt_s: float, time_us: int) -> None:
        """Move the mean by one IMU sample; q_wxyz is the attitude estimate (body FRD into NED)."""
        b = self._ba
        ax, ay, az = quat_rotate(q_wxyz, (accel_frd_mps2[0] - b[0], accel_frd_mps2[1] - b[1], accel_frd_mps2[2] - b[2]))
        a = (ax, ay, az + self._g)
        p, v, h = self._p, self._v, 0.5 * dt_s * dt_s
        self._p = (p[0] + v[0] * dt_s + a[0] * h, p[1] + v[1] * dt_s + a[1] * h, p[2] + v[2] * dt_s + a[2] * h)
        self._v = (v[0] + a[0] * dt_s, v[1] + a[1] * dt_s, v[2] + a[2] * dt_s)
        self._a = a
        self._time_us = time_us
        self._history.append((time_us, self._p, self._v, self._offset_p, self._offset_v))
        self._pending_s += dt_s
        if self._pending_s >= self._period_s:
            self._propagate_covariance(rotation_matrix(q_wxyz), self._pending_s)
            self._pending_s = 0.0

    def _propagate_covariance(self, rot: np.ndarray, t: float) -> None:
        f = self._f
        f[P, V] = self._eye3 * t
        f[V, BA] = -t * rot
        f[P, BA] = -0.5 * t * t * rot
        if t != self._q_time_s:
            self._q_time_s, self._q_step = t, self._q_rate * t + self._q_pos_cubic * (t * t * t)
        # Symmetrised at each fusion, not here: one product's rounding is far below the noise added.
        self._cov = f @ self._cov @ f.T + self._q_step

    def past_state(self, time_us: int) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at time_us (the newest history entry not after it), with every correction
        made since then added, so a late measurement is compared with the state it measured."""
        entry = None
        for item in reversed(self._history):
            entry = item
            if item[0] <= time_us:
                break
        if entry is None:
            return np.array(self._p), np.array(self._v)
        _, p, v, off_p, off_v = entry
        return np.array(p) + (self._offset_p - off_p), np.array(v) + (self._offset_v - off_v)

    def fuse_states(self, index: tuple[int, int, int], innovation: np.ndarray, variance: np.ndarray,
                    gate: float) -> Fusion:
        """Fuse a direct measurement of three states (z = x[index] + noise of these variances), innovation
        z - x[index], when y^T S^-1 y <= gate. Slices instead of products with a selection matrix."""
        pht = self._cov[:, index]
        s = pht[index, :] + np.diag(variance)
        s_inv = _inverse_3x3(s)
        s_inv_y = s_inv @ innovation
        ratio = float(innovation @ s_inv_y) / gate
        if not ratio <= 1.0:
            return Fusion(tuple(innovation.tolist()), ratio, False)
        cov = self._cov - (pht @ s_inv) @ pht.T
        self._cov = 0.5 * (cov + cov.T)
        self._apply(pht @ s_inv_y)
        return Fusion(tuple(innovation.tolist()), ratio, True)

    def fuse_baro(self, height_m: float, variance_m2: float, gate: float) -> Fusion:
        """Fuse a barometric height (-down + baro bias)."""
        innovation = height_m - (-self._p[2] + self._bb)
        cov = self._cov
        pht = cov[:, BB] - cov[:, 2]
        s = pht[BB] - pht[2] + variance_m2
        ratio = innovation * innovation / s / gate
        if not ratio <= 1.0:
            return Fusion((innovation,), ratio, False)
        self._cov = cov - np.outer(pht, pht) / s
        self._apply(pht * (innovation / s))
        return Fusion((innovation,), ratio, True)

    def _apply(self, dx: np.ndarray) -> None:
        d = dx.tolist()
        p, v, b = self._p, self._v, self._ba
        self._p = (p[0] + d[0], p[1] + d[1], p[2] + d[2])
        self._v = (v[0] + d[3], v[1] + d[4], v[2] + d[5])
        self._ba = (b[0] + d[6], b[1] + d[7], b[2] + d[8])
        self._bb += d[9]
        self._offset_p = self._offset_p + dx[P]
        self._offset_v = self._offset_v + dx[V]


def _vec3(v: Sequence[float] | np.ndarray) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def rotation_matrix(q: Quat) -> np.ndarray:
    """The rotation matrix taking body FRD vectors into NED."""
    w, x, y, z = q
    return np.array(((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
                     (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
                     (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))))


def _inverse_3x3(s: np.ndarray) -> np.ndarray:
    """The inverse of a symmetric positive 3 x 3 matrix in closed form (numpy's inv costs more than the
    arithmetic on a matrix this small)."""
    (a, b, c), (_, d, e), (_, _, f) = s.tolist()
    co_a, co_b, co_c = d * f - e * e, c * e - b * f, b * e - c * d
    inv_det = 1.0 / (a * co_a + b * co_b + c * co_c)
    return np.array(((co_a, co_b, co_c), (co_b, a * f - c * c, b * c - a * e),
                     (co_c, b * c - a * e, a * d - b * b))) * inv_det
