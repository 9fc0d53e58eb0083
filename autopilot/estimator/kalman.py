"""PositionKalman: position, velocity and an acceleration error per NED axis, and a baro bias, on plain floats.

State per axis (north, east, down): position (m), velocity (m/s) and the acceleration error (m/s^2) of
the prediction, with the baro bias (m) on the down axis. The prediction is v' = R f - b + g: the
accelerometer f rotated to NED by the attitude filter's estimate, less the axis's error b, plus
gravity. b is kept in NED rather than as the accelerometer's body-frame bias, as simple INS filters
do: it takes the body bias as rotated now and the attitude filter's tilt error (g times the tilt,
the larger of the two on this vehicle's class of IMU), and its random walk lets it follow either
as the vehicle turns. The axes then share no state, so the filter is three small ones: GPS
observes each axis's position and velocity directly and the baro only the down axis, and none
needs a matrix product. The north and east axes see the same model, noises and GPS variances, so
their covariances are equal and one is kept for both. Everything is plain floats: numpy costs
about a microsecond per call on arrays this small, and the 10-state filter this replaces spent
most of its time in such calls (tools/bench_sim.py). Measurements are fused with an innovation
check: the normalised innovation squared against a chi-square gate; a rejected measurement
changes nothing and is counted by the caller.

The mean moves at every IMU sample; the covariances every `predict_period_s` (10 ms, EKF2's
filter rate). GPS samples arrive late (their time_us is when they were measured), so they are
compared with the state of that time, kept in a short history, and the correction is applied to
the present (as PX4's EKF2 fuses on a delayed horizon, without its replay of the IMU).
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
"""The covariance's layout as `covariance` gives it: position NED, velocity NED, acceleration error NED, baro bias."""
HISTORY_LENGTH = 256
"""Past states kept for late measurements: 2.5 s at the 100 Hz IMU."""
OUTPUT_TAU_S = 0.25
"""The output's time constant for corrections (PX4 EKF2_TAU_POS and EKF2_TAU_VEL): a fusion moves the filter's state
at once and its output over this long, as EKF2's output predictor does. Applied at once, each GPS sample's step in the
velocity went through the velocity loop into a step of the tilt, and the rate loop saturated the rotors on 18% of the
physics steps of a still hover (1% on the true velocity)."""

AxisCovariance = tuple[float, float, float, float, float, float]
"""The upper triangle of one horizontal axis's 3 x 3 covariance (p, v, b), row by row: pp pv pb vv vb bb."""
DownCovariance = tuple[float, float, float, float, float, float, float, float, float, float]
"""The upper triangle of the down axis's 4 x 4 covariance (p, v, b, baro bias), row by row."""


@dataclass(frozen=True, slots=True)
class KalmanNoise:
    """Process noise densities and initial standard deviations."""

    accel_mps2_rthz: float = 0.2
    """The prediction's acceleration error (PX4 EKF2_ACC_NOISE's part, default 0.35). Below PX4's: more lets
    each GPS and baro sample jolt the velocity (0.5 gave 0.12 m/s of vertical velocity noise at rest, which
    the land detector's 0.25 m/s threshold reads as motion)."""
    accel_bias_walk_mps2_rts: float = 0.1
    """The acceleration error's random walk. PX4's EKF2_ACC_B_NOISE (3e-3) is for the accelerometer's bias alone;
    this state also carries the tilt error, which changes as the vehicle tilts and turns. At 3e-3 the x500's
    position error on the estimator's test flight was 15% larger (0.32 m RMS against 0.28 m); at 0.1 it is as the
    10-state filter's, whose body-frame bias was coupled to the attitude."""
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
        self._q_time_s, self._q_step = 0.0, (0.0, 0.0, 0.0, 0.0)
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
        """The last prediction's acceleration (accelerometer in NED, less the acceleration error, plus gravity)."""
        return self._a

    @property
    def accel_error_ned_mps2(self) -> Vec3:
        return self._b

    @property
    def baro_bias_m(self) -> float:
        return self._bb

    @property
    def covariance(self) -> np.ndarray:
        """The 10 x 10 covariance (STATE_SIZE's layout), zero between axes."""
        cov = np.zeros((STATE_SIZE, STATE_SIZE))
        for indices, upper in (((0, 3, 6), self._h), ((1, 4, 7), self._h), ((2, 5, 8, 9), self._d)):
            entries = iter(upper)
            for i, row in enumerate(indices):
                for col in indices[i:]:
                    cov[row, col] = cov[col, row] = next(entries)
        return cov

    def reset(self, pos_ned_m: Vec3, vel_ned_mps: Vec3, time_us: int, pos_std_m: float | None = None,
              vel_std_mps: float | None = None) -> None:
        """Start again at this state, with these standard deviations (the KalmanNoise initial ones by default)."""
        n = self._noise
        pos_var = (n.initial_pos_m if pos_std_m is None else pos_std_m) ** 2
        vel_var = (n.initial_vel_mps if vel_std_mps is None else vel_std_mps) ** 2
        self._p, self._v = _vec3(pos_ned_m), _vec3(vel_ned_mps)
        self._a: Vec3 = (0.0, 0.0, 0.0)
        self._b: Vec3 = (0.0, 0.0, 0.0)
        self._bb = 0.0
        b_var = n.initial_accel_bias_mps2 ** 2
        self._h: AxisCovariance = (pos_var, 0.0, 0.0, vel_var, 0.0, b_var)
        self._d: DownCovariance = (pos_var, 0.0, 0.0, 0.0, vel_var, 0.0, 0.0, b_var, 0.0, n.initial_baro_bias_m ** 2)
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
        rejection: a position reset alone would keep the velocity that ran it away. The horizontal standard
        deviations are the first axis's (north and east share one covariance)."""
        p, v, op, ov = self._p, self._v, self._offset_p, self._offset_v
        self._p, self._v = _vec3(pos_ned_m), _vec3(vel_ned_mps)
        self._offset_p = _shifted(op, pos_ned_m, p)
        self._offset_v = _shifted(ov, vel_ned_mps, v)
        self._out_p = self._out_v = (0.0, 0.0, 0.0)  # a reset is a jump of the output too, as EKF2's
        h, d = self._h, self._d
        self._h = (pos_std_m[0] ** 2, 0.0, 0.0, vel_std_mps[0] ** 2, 0.0, h[5])
        self._d = (pos_std_m[2] ** 2, 0.0, 0.0, 0.0, vel_std_mps[2] ** 2, 0.0, 0.0, d[7], d[8], d[9])

    def predict(self, q_wxyz: Quat, accel_frd_mps2: Vec3, dt_s: float, time_us: int) -> None:
        """Move the mean by one IMU sample; q_wxyz is the attitude estimate (body FRD into NED)."""
        fx, fy, fz = quat_rotate(q_wxyz, accel_frd_mps2)
        b = self._b
        a = (fx - b[0], fy - b[1], fz - b[2] + self._g)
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
            self._propagate_covariance(self._pending_s)
            self._pending_s = 0.0

    def _propagate_covariance(self, t: float) -> None:
        """P' = F P F^T + Q per axis, F = [[1, t, -t^2/2], [0, 1, -t], [0, 0, 1]] (and 1 for the baro bias)."""
        if t != self._q_time_s:
            n = self._noise
            q_v = n.accel_mps2_rthz ** 2
            # Position noise from the velocity noise over a step: the continuous model's t^3 / 3 term.
            self._q_time_s, self._q_step = t, (q_v * t * t * t / 3.0, q_v * t, n.accel_bias_walk_mps2_rts ** 2 * t,
                                               n.baro_bias_walk_m_rts ** 2 * t)
        qp, qv, qb, qbb = self._q_step
        k, m = -0.5 * t * t, -t
        pp, pv, pb, vv, vb, bb = self._h
        # F P, rows 0 and 1 (row 2 is P's own).
        r00, r01, r02 = pp + t * pv + k * pb, pv + t * vv + k * vb, pb + t * vb + k * bb
        r11, r12 = vv + m * vb, vb + m * bb
        self._h = (r00 + t * r01 + k * r02 + qp, r01 + m * r02, r02, r11 + m * r12 + qv, r12, bb + qb)
        pp, pv, pb, pz, vv, vb, vz, bb, bz, zz = self._d
        r00, r01, r02 = pp + t * pv + k * pb, pv + t * vv + k * vb, pb + t * vb + k * bb
        r11, r12 = vv + m * vb, vb + m * bb
        self._d = (r00 + t * r01 + k * r02 + qp, r01 + m * r02, r02, pz + t * vz + k * bz, r11 + m * r12 + qv, r12,
                   vz + m * bz, bb + qb, bz, zz + qbb)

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

    def fuse_position(self, innovation: Vec3, horizontal_var: float, down_var: float, gate: float) -> Fusion:
        """Fuse a position measurement (z = position + noise of these variances), innovation z - position, when
        its normalised innovation squared is within the gate (3 degrees of freedom)."""
        return self._fuse_direct(0, innovation, horizontal_var, down_var, gate)

    def fuse_velocity(self, innovation: Vec3, horizontal_var: float, down_var: float, gate: float) -> Fusion:
        """As fuse_position, for a velocity measurement."""
        return self._fuse_direct(1, innovation, horizontal_var, down_var, gate)

    def _fuse_direct(self, state: int, innovation: Vec3, horizontal_var: float, down_var: float,
                     gate: float) -> Fusion:
        """Each axis observes its own state `state` (0 position, 1 velocity): three scalar updates, the north
        and east ones alike on the covariance they share."""
        h, d = self._h, self._d
        # The observed state's column of each axis's covariance (P H^T).
        col_h = (h[0], h[1], h[2]) if state == 0 else (h[1], h[3], h[4])
        col_d = (d[0], d[1], d[2], d[3]) if state == 0 else (d[1], d[4], d[5], d[6])
        s_h, s_d = col_h[state] + horizontal_var, col_d[state] + down_var
        y_n, y_e, y_d = innovation
        ratio = ((y_n * y_n + y_e * y_e) / s_h + y_d * y_d / s_d) / gate
        if not ratio <= 1.0:
            return Fusion(innovation, ratio, False)
        self._h, self._d = _downdated_3(h, col_h, s_h), _downdated_4(d, col_d, s_d)
        g_n, g_e, g_d = y_n / s_h, y_e / s_h, y_d / s_d
        n0, n1, n2 = col_h
        d0, d1, d2, d3 = col_d
        self._apply((n0 * g_n, n0 * g_e, d0 * g_d), (n1 * g_n, n1 * g_e, d1 * g_d), (n2 * g_n, n2 * g_e, d2 * g_d),
                    d3 * g_d)
        return Fusion(innovation, ratio, True)

    def fuse_baro(self, height_m: float, variance_m2: float, gate: float) -> Fusion:
        """Fuse a barometric height (-down + baro bias)."""
        innovation = height_m - (-self._p[2] + self._bb)
        d = self._d
        # P H^T with H = (-1, 0, 0, 1) on the down axis.
        col = (d[3] - d[0], d[6] - d[1], d[8] - d[2], d[9] - d[3])
        s = col[3] - col[0] + variance_m2
        ratio = innovation * innovation / s / gate
        if not ratio <= 1.0:
            return Fusion((innovation,), ratio, False)
        self._d = _downdated_4(d, col, s)
        gain = innovation / s
        self._apply((0.0, 0.0, col[0] * gain), (0.0, 0.0, col[1] * gain), (0.0, 0.0, col[2] * gain), col[3] * gain)
        return Fusion((innovation,), ratio, True)

    def _apply(self, dp: Vec3, dv: Vec3, db: Vec3, dbb: float) -> None:
        p, v, b, op, ov = self._p, self._v, self._b, self._offset_p, self._offset_v
        out_p, out_v = self._out_p, self._out_v
        self._p = (p[0] + dp[0], p[1] + dp[1], p[2] + dp[2])
        self._v = (v[0] + dv[0], v[1] + dv[1], v[2] + dv[2])
        self._b = (b[0] + db[0], b[1] + db[1], b[2] + db[2])
        self._bb += dbb
        self._offset_p = (op[0] + dp[0], op[1] + dp[1], op[2] + dp[2])
        self._offset_v = (ov[0] + dv[0], ov[1] + dv[1], ov[2] + dv[2])
        self._out_p = (out_p[0] + dp[0], out_p[1] + dp[1], out_p[2] + dp[2])
        self._out_v = (out_v[0] + dv[0], out_v[1] + dv[1], out_v[2] + dv[2])


def _downdated_3(p: AxisCovariance, c: Vec3, s: float) -> AxisCovariance:
    """P - c c^T / s on the upper triangle of a 3 x 3 covariance."""
    c0, c1, c2 = c[0] / s, c[1] / s, c[2] / s
    return (p[0] - c0 * c[0], p[1] - c0 * c[1], p[2] - c0 * c[2], p[3] - c1 * c[1], p[4] - c1 * c[2],
            p[5] - c2 * c[2])


def _downdated_4(p: DownCovariance, c: tuple[float, float, float, float], s: float) -> DownCovariance:
    """P - c c^T / s on the upper triangle of a 4 x 4 covariance."""
    c0, c1, c2, c3 = c[0] / s, c[1] / s, c[2] / s, c[3] / s
    return (p[0] - c0 * c[0], p[1] - c0 * c[1], p[2] - c0 * c[2], p[3] - c0 * c[3], p[4] - c1 * c[1],
            p[5] - c1 * c[2], p[6] - c1 * c[3], p[7] - c2 * c[2], p[8] - c2 * c[3], p[9] - c3 * c[3])


def _shifted(offset: Vec3, new: Vec3, old: Vec3) -> Vec3:
    """The correction offset after a jump from old to new."""
    return (offset[0] + (new[0] - old[0]), offset[1] + (new[1] - old[1]), offset[2] + (new[2] - old[2]))


def _vec3(v: Sequence[float] | np.ndarray) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))
