"""PositionKalman: position, velocity, accelerometer bias and baro bias in one linear Kalman filter.

State (10): position NED (m), velocity NED (m/s), accelerometer bias FRD (m/s^2), baro bias (m).
Prediction uses the accelerometer rotated to NED by the attitude filter's estimate, less its
bias, plus gravity: v' = R (f - b_a) + g. The mean moves at every IMU sample (plain floats);
the covariance moves every `predict_period_s` (10 ms, EKF2's filter rate) with numpy, whose calls
cost microseconds each, since it changes slowly: the transition matrix's 21 changing entries are
written with one indexed store and the first product goes into a preallocated array. Measurements
are fused with an innovation check: the normalised innovation squared y^T S^-1 y against a
chi-square gate; a rejected measurement changes nothing and is counted by the caller. Every measurement
here observes states directly (GPS) or as a difference of two (baro), so the fusions use slices of
the covariance, not products with a measurement matrix.

GPS samples arrive late (their time_us is when they were measured), so they are compared with
the state of that time, kept in a short history, and the correction is applied to the present
(as PX4's EKF2 fuses on a delayed horizon, without its replay of the IMU).
"""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from sim.frames import quat_rotate
from sim.vec3 import Vec3

Quat = tuple[float, float, float, float]

STATE_SIZE = 10
P, V, BA, BB = slice(0, 3), slice(3, 6), slice(6, 9), 9
HISTORY_LENGTH = 256
"""Past states kept for late measurements: 1 s at a 250 Hz IMU."""
OUTPUT_TAU_S = 0.25
"""The output's time constant for corrections (PX4 EKF2_TAU_POS and EKF2_TAU_VEL): a fusion moves the filter's state
at once and its output over this long, as EKF2's output predictor does. Applied at once, each GPS sample's step in the
velocity went through the velocity loop into a step of the tilt, and the rate loop saturated the rotors on 18% of the
physics steps of a still hover (1% on the true velocity)."""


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


class Fusion(NamedTuple):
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
        self._f_t = self._f.T
        self._f_flat = self._f.reshape(-1)
        self._f_product = np.empty((STATE_SIZE, STATE_SIZE))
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
        """The output: the state less the corrections not yet passed on (OUTPUT_TAU_S)."""
        p, o = self._p, self._out_p
        return (p[0] - o[0], p[1] - o[1], p[2] - o[2])

    @property
    def vel_ned_mps(self) -> Vec3:
        v, o = self._v, self._out_v
        return (v[0] - o[0], v[1] - o[1], v[2] - o[2])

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
        self._offset_p: Vec3 = (0.0, 0.0, 0.0)
        self._offset_v: Vec3 = (0.0, 0.0, 0.0)
        self._out_p: Vec3 = (0.0, 0.0, 0.0)
        self._out_v: Vec3 = (0.0, 0.0, 0.0)
        self._out_decay_dt_s, self._out_decay = 0.0, 1.0
        self._history: collections.deque[tuple[int, Vec3, Vec3, Vec3, Vec3]] = collections.deque(
            maxlen=HISTORY_LENGTH)
        self._time_us = time_us

    def reset_position_velocity(self, pos_ned_m: Vec3, pos_std_m: Vec3, vel_ned_mps: Vec3, vel_std_mps: Vec3) -> None:
        """Jump the position and the velocity (and forget their correlations), as EKF2 does after a long GPS
        rejection: a position reset alone would keep the velocity that ran it away."""
        p, v, op, ov = self._p, self._v, self._offset_p, self._offset_v
        self._p, self._v = _vec3(pos_ned_m), _vec3(vel_ned_mps)
        self._offset_p = _shifted(op, pos_ned_m, p)
        self._offset_v = _shifted(ov, vel_ned_mps, v)
        self._out_p = self._out_v = (0.0, 0.0, 0.0)  # a reset is a jump of the output too, as EKF2's
        cov = self._cov
        cov[0:6, :] = 0.0
        cov[:, 0:6] = 0.0
        cov[P, P] = np.diag(np.square(pos_std_m))
        cov[V, V] = np.diag(np.square(vel_std_mps))

    def predict(self, q_wxyz: Quat, accel_frd_mps2: Vec3, dt_s: float, time_us: int) -> None:
        """Move the mean by one IMU sample; q_wxyz is the attitude estimate (body FRD into NED)."""
        b = self._ba
        ax, ay, az = quat_rotate(q_wxyz, (accel_frd_mps2[0] - b[0], accel_frd_mps2[1] - b[1], accel_frd_mps2[2] - b[2]))
        a = (ax, ay, az + self._g)
        p, v, h = self._p, self._v, 0.5 * dt_s * dt_s
        self._p = (p[0] + v[0] * dt_s + a[0] * h, p[1] + v[1] * dt_s + a[1] * h, p[2] + v[2] * dt_s + a[2] * h)
        self._v = (v[0] + a[0] * dt_s, v[1] + a[1] * dt_s, v[2] + a[2] * dt_s)
        self._a = a
        if dt_s != self._out_decay_dt_s:
            self._out_decay_dt_s, self._out_decay = dt_s, math.exp(-dt_s / OUTPUT_TAU_S)
        k, op, ov = self._out_decay, self._out_p, self._out_v
        self._out_p, self._out_v = (op[0] * k, op[1] * k, op[2] * k), (ov[0] * k, ov[1] * k, ov[2] * k)
        self._time_us = time_us
        self._history.append((time_us, self._p, self._v, self._offset_p, self._offset_v))
        self._pending_s += dt_s
        if self._pending_s >= self._period_s:
            self._propagate_covariance(q_wxyz, self._pending_s)
            self._pending_s = 0.0

    def _propagate_covariance(self, q_wxyz: Quat, t: float) -> None:
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = rotation_entries(q_wxyz)
        v, p = -t, -0.5 * t * t
        self._f_flat[_F_CHANGING] = (t, t, t, v * r0, v * r1, v * r2, v * r3, v * r4, v * r5, v * r6, v * r7, v * r8,
                                     p * r0, p * r1, p * r2, p * r3, p * r4, p * r5, p * r6, p * r7, p * r8)
        if t != self._q_time_s:
            self._q_time_s, self._q_step = t, self._q_rate * t + self._q_pos_cubic * (t * t * t)
        # Symmetrised at each fusion, not here: one product's rounding is far below the noise added.
        # np.dot, not matmul: the same BLAS product without the ufunc machinery's per-call cost.
        cov = np.dot(np.dot(self._f, self._cov, out=self._f_product), self._f_t)
        cov += self._q_step
        self._cov = cov

    def past_state(self, time_us: int) -> tuple[Vec3, Vec3]:
        """Position and velocity at time_us (the newest history entry not after it), with every correction
        made since then added, so a late measurement is compared with the state it measured."""
        entry = None
        for item in reversed(self._history):
            entry = item
            if item[0] <= time_us:
                break
        if entry is None:
            return self._p, self._v
        _, p, v, then_p, then_v = entry
        op, ov = self._offset_p, self._offset_v
        return ((p[0] + (op[0] - then_p[0]), p[1] + (op[1] - then_p[1]), p[2] + (op[2] - then_p[2])),
                (v[0] + (ov[0] - then_v[0]), v[1] + (ov[1] - then_v[1]), v[2] + (ov[2] - then_v[2])))

    def fuse_states(self, index: slice, innovation: Vec3, variance: Vec3, gate: float) -> Fusion:
        """Fuse a direct measurement of three states (z = x[index] + noise of these variances), innovation
        z - x[index], when y^T S^-1 y <= gate. Slices instead of products with a selection matrix; the
        3 x 3 inverse and the test ratio on plain floats. The products that move the state and the
        covariance stay numpy's (np.dot: matmul's BLAS calls without the ufunc machinery's per-call cost):
        BLAS rounds them its own way, and plain-float sums would change the filter's results in the last bit."""
        # Column-major, as fancy indexing (cov[:, (0, 1, 2)]) lays it out: BLAS's rounding depends on the layout.
        pht = self._cov[:, index].copy(order="F")
        (a, b, c), (_, d, e), (_, _, f) = pht[index, :].tolist()
        s_inv = np.array(_inverse_3x3(a + variance[0], b, c, d + variance[1], e, f + variance[2]))
        s_inv_y = np.dot(s_inv, innovation)
        k0, k1, k2 = s_inv_y.tolist()
        ratio = (innovation[0] * k0 + innovation[1] * k1 + innovation[2] * k2) / gate
        if not ratio <= 1.0:
            return Fusion(innovation, ratio, False)
        cov = self._cov - np.dot(np.dot(pht, s_inv), pht.T)
        cov += cov.T
        cov *= 0.5
        self._cov = cov
        self._apply(np.dot(pht, s_inv_y).tolist())
        return Fusion(innovation, ratio, True)

    def fuse_baro(self, height_m: float, variance_m2: float, gate: float) -> Fusion:
        """Fuse a barometric height (-down + baro bias)."""
        innovation = height_m - (-self._p[2] + self._bb)
        cov = self._cov
        column = cov[:, BB] - cov[:, 2]
        pht = column.tolist()
        s = (pht[BB] - pht[2]) + variance_m2
        ratio = innovation * innovation / s / gate
        if not ratio <= 1.0:
            return Fusion((innovation,), ratio, False)
        outer = np.multiply.outer(column, column)
        outer /= s
        self._cov = cov - outer
        gain = innovation / s
        self._apply([x * gain for x in pht])
        return Fusion((innovation,), ratio, True)

    def _apply(self, d: list[float]) -> None:
        p, v, b, op, ov = self._p, self._v, self._ba, self._offset_p, self._offset_v
        self._p = (p[0] + d[0], p[1] + d[1], p[2] + d[2])
        self._v = (v[0] + d[3], v[1] + d[4], v[2] + d[5])
        self._ba = (b[0] + d[6], b[1] + d[7], b[2] + d[8])
        self._bb += d[9]
        self._offset_p = (op[0] + d[0], op[1] + d[1], op[2] + d[2])
        self._offset_v = (ov[0] + d[3], ov[1] + d[4], ov[2] + d[5])
        out_p, out_v = self._out_p, self._out_v
        self._out_p = (out_p[0] + d[0], out_p[1] + d[1], out_p[2] + d[2])
        self._out_v = (out_v[0] + d[3], out_v[1] + d[4], out_v[2] + d[5])


def _shifted(offset: Vec3, new: Vec3, old: Vec3) -> Vec3:
    """The correction offset after a jump from old to new."""
    return (offset[0] + (new[0] - old[0]), offset[1] + (new[1] - old[1]), offset[2] + (new[2] - old[2]))


def _vec3(v: Sequence[float] | np.ndarray) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))


def rotation_entries(q: Quat) -> tuple[float, ...]:
    """The rotation matrix taking body FRD vectors into NED, row by row (9 floats)."""
    w, x, y, z = q
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
            2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
            2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))


def _flat_indices(rows: range, cols: range) -> list[int]:
    return [r * STATE_SIZE + c for r in rows for c in cols]


_F_CHANGING = np.array([r * STATE_SIZE + r + 3 for r in range(3)]
                       + _flat_indices(range(3, 6), range(6, 9)) + _flat_indices(range(0, 3), range(6, 9)))
"""The transition matrix's entries that change with the step and the attitude, in row-major order:
d(position)/d(velocity) (the step), d(velocity)/d(accel bias) and d(position)/d(accel bias) (the rotation)."""


def _inverse_3x3(a: float, b: float, c: float, d: float, e: float, f: float) -> tuple[Vec3, Vec3, Vec3]:
    """The inverse of the symmetric positive 3 x 3 matrix ((a, b, c), (b, d, e), (c, e, f)) in closed
    form (numpy's inv costs more than the arithmetic on a matrix this small)."""
    co_a, co_b, co_c = d * f - e * e, c * e - b * f, b * e - c * d
    k = 1.0 / (a * co_a + b * co_b + c * co_c)
    m = (b * c - a * e) * k
    return ((co_a * k, co_b * k, co_c * k), (co_b * k, (a * f - c * c) * k, m), (co_c * k, m, (a * d - b * b) * k))
