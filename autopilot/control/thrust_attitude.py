"""Acceleration and yaw -> collective thrust and attitude setpoint (PX4's ControlMath thrust-to-attitude).

The rotors must supply the specific force f = a_sp - (0, 0, g) (NED); they push along body -z,
so the body z axis of the setpoint points along -f, the collective thrust is T = m * |f|, and
the heading is the yaw setpoint (body x in the plane of the yaw direction and body z).
Thrust is normalised to the vehicle's full thrust (all rotors at command 1).
"""

from __future__ import annotations

import math

from autopilot.control.pid import clamp
from sim.vec3 import Vec3

Quat = tuple[float, float, float, float]


class ThrustAttitude:
    def __init__(self, mass_kg: float, full_thrust_n: float, gravity_mps2: float) -> None:
        self._mass_kg = mass_kg
        self._full_thrust_n = full_thrust_n
        self._g = gravity_mps2
        self._thrust_min = 0.0
        self._thrust_max = 1.0

    def set_thrust_limits(self, minimum: float, maximum: float) -> None:
        """Collective thrust range, normalised to full thrust."""
        self._thrust_min, self._thrust_max = minimum, maximum

    def reset(self) -> None:
        """Stateless: nothing to reset (kept for the cascade's uniform interface)."""

    def update(self, acc_sp_ned_mps2: Vec3, yaw_sp_rad: float) -> tuple[float, Quat]:
        """(normalised collective thrust, attitude setpoint quaternion w, x, y, z)."""
        fx, fy, fz = acc_sp_ned_mps2[0], acc_sp_ned_mps2[1], acc_sp_ned_mps2[2] - self._g
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        if norm < 1e-6:
            # Free fall requested: no thrust direction to follow, so stay level.
            return self._thrust_min, _quat_from_body_z((0.0, 0.0, 1.0), yaw_sp_rad)
        thrust = clamp(self._mass_kg * norm / self._full_thrust_n, self._thrust_min, self._thrust_max)
        return thrust, _quat_from_body_z((-fx / norm, -fy / norm, -fz / norm), yaw_sp_rad)


def _quat_from_body_z(z: Vec3, yaw_rad: float) -> Quat:
    """The attitude whose body z axis (NED) is the unit vector z and whose heading is yaw_rad."""
    zx, zy, zz = z
    yx, yy = -math.sin(yaw_rad), math.cos(yaw_rad)
    # body x = y_yaw x z, flipped when upside down so the heading stays the yaw.
    xx, xy, xz = yy * zz, -yx * zz, yx * zy - yy * zx
    if zz < 0.0:
        xx, xy, xz = -xx, -xy, -xz
    norm = math.sqrt(xx * xx + xy * xy + xz * xz)
    if norm < 1e-9:
        # z horizontal and along the yaw direction's normal: any x in the horizontal plane will do.
        xx, xy, xz, norm = 0.0, 0.0, 1.0, 1.0
    xx, xy, xz = xx / norm, xy / norm, xz / norm
    bx, by, bz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
    return quat_from_rotation(xx, bx, zx, xy, by, zy, xz, bz, zz)


def quat_from_rotation(r00: float, r01: float, r02: float, r10: float, r11: float, r12: float,
                       r20: float, r21: float, r22: float) -> Quat:
    """Unit quaternion (w, x, y, z, w >= 0) of a rotation matrix given row by row (Shepperd's method)."""
    trace = r00 + r11 + r22
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = (0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s)
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        q = ((r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s)
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        q = ((r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        q = ((r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s)
    return q if q[0] >= 0.0 else (-q[0], -q[1], -q[2], -q[3])
