"""An analytic flight for the estimator's tests: a figure-eight with a climb and a slow yaw, as true QuadStates.

The attitude points the body's -z axis along the specific force a - g (as a multirotor's
thrust does), so the accelerometer reads thrust only; body rates come from the quaternion's
derivative (central difference).
"""

from __future__ import annotations

import math

from sim import vec3
from sim.frames import quat_conjugate, quat_multiply, quat_normalize
from sim.quadrotor.simulator import QuadState

G_MPS2 = 9.81
A_M, OMEGA_RADPS = 3.0, 0.45


def _kinematics(t: float) -> tuple[vec3.Vec3, vec3.Vec3, vec3.Vec3]:
    w = OMEGA_RADPS
    s, c, s2, c2 = math.sin(w * t), math.cos(w * t), math.sin(2 * w * t), math.cos(2 * w * t)
    pos = (A_M * s, 0.5 * A_M * s2, -2.0 - 0.5 * math.sin(0.3 * t))
    vel = (A_M * w * c, A_M * w * c2, -0.15 * math.cos(0.3 * t))
    acc = (-A_M * w * w * s, -2.0 * A_M * w * w * s2, 0.045 * math.sin(0.3 * t))
    return pos, vel, acc


def _attitude(t: float) -> tuple[float, float, float, float]:
    _, _, acc = _kinematics(t)
    specific_force = vec3.sub(acc, (0.0, 0.0, G_MPS2))
    zb = vec3.scale(specific_force, -1.0 / vec3.norm(specific_force))  # body z (down) in NED
    yaw = 0.4 * math.sin(0.2 * t)
    heading = (math.cos(yaw), math.sin(yaw), 0.0)
    yb = vec3.unit(vec3.cross(zb, heading), fallback=(0.0, 1.0, 0.0))  # the body is never vertical here
    xb = vec3.cross(yb, zb)
    return _quat_from_columns(xb, yb, zb)


def truth_at(t: float) -> QuadState:
    pos, vel, acc = _kinematics(t)
    h = 1e-5
    q0, q1, q = _attitude(t - h), _attitude(t + h), _attitude(t)
    dq = tuple((b - a) / (2 * h) for a, b in zip(q0, q1, strict=True))
    rate = quat_multiply(quat_conjugate(q), dq)  # type: ignore[arg-type]
    return QuadState(round(t * 1e6), pos, vel, acc, q, (2 * rate[1], 2 * rate[2], 2 * rate[3]),  # type: ignore[arg-type]
                     (0.5,) * 4)


def _quat_from_columns(x, y, z):
    m00, m01, m02 = x[0], y[0], z[0]
    m10, m11, m12 = x[1], y[1], z[1]
    m20, m21, m22 = x[2], y[2], z[2]
    w = math.sqrt(max(0.0, 1.0 + m00 + m11 + m22)) / 2.0
    return quat_normalize((w, (m21 - m12) / (4 * w), (m02 - m20) / (4 * w), (m10 - m01) / (4 * w)))
