"""Frame conversions and quaternion helpers: the one place ENU and NED meet.

Map files and the planner use ENU (x east, y north, z up); the autopilot and every MAVLink
message use NED world and FRD body frames. `ned = (y_enu, x_enu, -z_enu)`, and the same swap
maps NED back to ENU.

Quaternions are (w, x, y, z) tuples of floats and rotate body (FRD) vectors into the world
(NED) frame, as PX4's `attitude.q`. Euler angles are (roll, pitch, yaw) in radians, ZYX
intrinsic order as PX4's `matrix::Euler`. The quaternion helpers use plain floats and the
math module because the dynamics and the controllers call them on every step; numpy costs
about a microsecond per call on vectors this small.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np

from sim.vec3 import Vec3

Quat = tuple[float, float, float, float]

QUAT_IDENTITY: Quat = (1.0, 0.0, 0.0, 0.0)


@overload
def enu_to_ned(v: np.ndarray) -> np.ndarray: ...
@overload
def enu_to_ned(v: tuple[float, float, float] | list[float]) -> Vec3: ...
def enu_to_ned(v):
    """ENU vector(s) to NED: a 3-sequence gives a tuple of floats, an (..., 3) array an array."""
    if isinstance(v, np.ndarray):
        return _swap_xy_negate_z(v)
    x, y, z = v
    return (float(y), float(x), -float(z))


@overload
def ned_to_enu(v: np.ndarray) -> np.ndarray: ...
@overload
def ned_to_enu(v: tuple[float, float, float] | list[float]) -> Vec3: ...
def ned_to_enu(v):
    """NED vector(s) to ENU: the same swap as `enu_to_ned`, which is its own inverse."""
    return enu_to_ned(v)


def _swap_xy_negate_z(v: np.ndarray) -> np.ndarray:
    if v.shape[-1:] != (3,):
        raise ValueError(f"expected an array of shape (..., 3), got {v.shape}")
    out = np.empty(v.shape, dtype=np.result_type(v.dtype, np.float64))
    out[..., 0] = v[..., 1]
    out[..., 1] = v[..., 0]
    out[..., 2] = -v[..., 2]
    return out


_HALF_SQRT2 = math.sqrt(0.5)


def flu_enu_xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    """Attitudes (N, 4) w,x,y,z rotating FRD body into NED, as (N, 4) x,y,z,w rotating FLU body into ENU
    (Rerun's convention). The product NED->ENU * q * FLU->FRD, written out: NED->ENU is a half turn about
    (1, 1, 0)/sqrt 2, quaternion (0, h, h, 0) with h = sqrt(1/2), and FLU->FRD a half turn about x, (0, 1, 0, 0);
    the sign is chosen so that a level vehicle facing north is (0, 0, h, h), a quarter turn about up."""
    w, x, y, z = q_wxyz.T
    return _HALF_SQRT2 * np.stack([x + y, x - y, w - z, w + z], axis=1)


def quat_multiply(a: Quat, b: Quat) -> Quat:
    """Hamilton product a * b: the rotation b followed by a."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_conjugate(q: Quat) -> Quat:
    """The inverse rotation of a unit quaternion."""
    w, x, y, z = q
    return (w, -x, -y, -z)


def quat_normalize(q: Quat) -> Quat:
    """q scaled to unit norm; raises ValueError for a zero or non-finite quaternion."""
    w, x, y, z = q
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if not (norm > 0.0 and math.isfinite(norm)):
        raise ValueError(f"cannot normalise quaternion {q}")
    return (w / norm, x / norm, y / norm, z / norm)


def quat_rotate(q: Quat, v: Vec3) -> Vec3:
    """Rotate v by the unit quaternion q (q v q*), e.g. a body FRD vector into NED."""
    w, qx, qy, qz = q
    vx, vy, vz = v
    # t = 2 (q_vec x v); v' = v + w t + q_vec x t: two cross products instead of two Hamilton products.
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (
        vx + w * tx + (qy * tz - qz * ty),
        vy + w * ty + (qz * tx - qx * tz),
        vz + w * tz + (qx * ty - qy * tx),
    )


def quat_rotate_inverse(q: Quat, v: Vec3) -> Vec3:
    """Rotate v by the inverse of the unit quaternion q (q* v q), e.g. a NED vector into body FRD."""
    return quat_rotate(quat_conjugate(q), v)


def quat_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Quat:
    """Unit quaternion of the ZYX Euler angles (yaw, then pitch, then roll), as PX4."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def quat_to_euler(q: Quat) -> Vec3:
    """(roll, pitch, yaw) in radians of a unit quaternion; pitch in [-pi/2, pi/2]."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    # Rounding can push the sine a hair past +-1 at gimbal lock.
    sin_pitch = max(-1.0, min(1.0, 2.0 * (w * y - z * x)))
    pitch = math.asin(sin_pitch)
    return (roll, pitch, quat_yaw(q))


def quat_yaw(q: Quat) -> float:
    """The yaw (radians, in (-pi, pi]) of quat_to_euler, without the roll and pitch."""
    w, x, y, z = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
