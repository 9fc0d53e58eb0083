"""Attitude control: quaternion error -> body-rate setpoint, after PX4's AttitudeControl (pure).

As PX4, the thrust direction comes first: the reduced attitude turns the body z axis onto the
setpoint's by the shortest rotation, ignoring the heading, and the heading error left beyond it
counts with the yaw weight yaw_w = MC_YAW_P / mean(MC_ROLL_P, MC_PITCH_P) (clipped to [0, 1]),
PX4's split of the gains (AttitudeControl::setProportionalGain): every axis uses the roll/pitch
gain, yaw scaled by yaw_w. For small errors the rates are P times the angle errors (1 / P the
time constant; the seed paper's tau = 0.8 s is P = 1.25, its yaw weight 0.4 a MC_YAW_P of 0.5).

One departure from PX4: PX4 takes a single error quaternion to the mixed attitude (the reduced
one turned by yaw_w of the heading error), whose roll/pitch part is the tilt error rotated by
half the weighted heading error. For a stiff tilt loop that is harmless; for the tello's slow
one (P = 1.25) a 180 deg heading change during an offboard reversal at 2 m/s rotated the tilt
correction by 36 deg and the velocity loop spiralled out (peaks of 4-11 m/s). Here the tilt error
(to the reduced attitude) and the heading error (about the thrust axis) are applied separately,
so a heading change does not disturb the thrust direction and with it the velocity. A yaw-rate
feed-forward about the world's down axis is added in body axes, then each axis is limited to
MC_*RATE_MAX. Brescianini, Hehn and D'Andrea, "Nonlinear quadrocopter attitude control", ETH
Zurich 2013, is the method PX4 cites.
"""

from __future__ import annotations

import math

from autopilot.control.pid import clamp
from sim.vec3 import Vec3

Quat = tuple[float, float, float, float]

_ANTIPARALLEL = 1.0 - 1e-5
"""|x| or |y| of the reduced rotation above this: the thrust axes are opposite, the full attitude is used."""


class AttitudeControl:
    def __init__(self) -> None:
        self._p: Vec3 = (0.0, 0.0, 0.0)
        self._yaw_weight = 1.0
        self._rate_max: Vec3 = (math.inf, math.inf, math.inf)

    def set_gains(self, p_roll: float, p_pitch: float, p_yaw: float) -> None:
        """MC_ROLL_P, MC_PITCH_P, MC_YAW_P (1/s); the yaw gain becomes the yaw weight (PX4's setProportionalGain)."""
        roll_pitch = 0.5 * (p_roll + p_pitch)
        self._yaw_weight = clamp(p_yaw / roll_pitch, 0.0, 1.0) if roll_pitch > 0.0 else 0.0
        self._p = (p_roll, p_pitch, roll_pitch)

    def set_rate_limits(self, roll_radps: float, pitch_radps: float, yaw_radps: float) -> None:
        self._rate_max = (roll_radps, pitch_radps, yaw_radps)

    def reset(self) -> None:
        """Stateless: nothing to reset (kept for the cascade's uniform interface)."""

    def update(self, q_wxyz: Quat, q_sp_wxyz: Quat, yawspeed_ff_radps: float = 0.0) -> Vec3:
        """Body-rate setpoint FRD (rad/s).

        The products with a conjugate are written out with the conjugate's signs folded in, and only the
        components used are formed: this runs at 250 Hz. Negation is exact, so every result is the one of
        quat_multiply(quat_conjugate(a), b) to the bit."""
        w, x, y, z = q_wxyz
        rw, rx, ry, rz = _reduced(q_wxyz, q_sp_wxyz)
        # conj(q) * reduced: the tilt error in the body frame.
        ew = w * rw + x * rx + y * ry + z * rz
        ex = w * rx - x * rw - y * rz + z * ry
        ey = w * ry + x * rz - y * rw - z * rx
        ez = w * rz - x * ry + y * rx - z * rw
        sign = 2.0 if ew >= 0.0 else -2.0
        p = self._p
        rate_x, rate_y, rate_z = sign * p[0] * ex, sign * p[1] * ey, sign * p[2] * ez
        # conj(reduced) * q_sp, its w and z: the heading error about the thrust axis.
        sw, sx, sy, sz = q_sp_wxyz
        mw = rw * sw + rx * sx + ry * sy + rz * sz
        mz = rw * sz - rx * sy + ry * sx - rz * sw
        if mw < 0.0:  # the short way round
            mz = -mz
        # PX4's law: yaw_w of the half angle, then the error quaternion's imaginary part, 2 sin(yaw_w * angle / 2)
        half = math.asin(-1.0 if mz < -1.0 else 1.0 if mz > 1.0 else mz)
        rate_z += p[2] * 2.0 * math.sin(self._yaw_weight * half)
        if yawspeed_ff_radps:
            # The world's down axis seen in the body frame: third row of R(q).
            rate_x += yawspeed_ff_radps * 2.0 * (x * z - w * y)
            rate_y += yawspeed_ff_radps * 2.0 * (y * z + w * x)
            rate_z += yawspeed_ff_radps * (1.0 - 2.0 * (x * x + y * y))
        mx, my, mzr = self._rate_max
        return (-mx if rate_x < -mx else mx if rate_x > mx else rate_x,
                -my if rate_y < -my else my if rate_y > my else rate_y,
                -mzr if rate_z < -mzr else mzr if rate_z > mzr else rate_z)


def _reduced(q: Quat, q_sp: Quat) -> Quat:
    """The attitude with the setpoint's thrust axis reached from q by the shortest rotation (heading ignored).
    The body z axes (third columns of R), their cross and dot products and the normalisation are written out."""
    w, x, y, z = q
    aw, ax, ay, az = q_sp
    ez0, ez1, ez2 = 2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)
    sp0, sp1, sp2 = 2.0 * (ax * az + aw * ay), 2.0 * (ay * az - aw * ax), 1.0 - 2.0 * (ax * ax + ay * ay)
    tw = 1.0 + (ez0 * sp0 + ez1 * sp1 + ez2 * sp2)
    tx, ty, tz = ez1 * sp2 - ez2 * sp1, ez2 * sp0 - ez0 * sp2, ez0 * sp1 - ez1 * sp0  # world frame
    n = math.sqrt(tw * tw + tx * tx + ty * ty + tz * tz)
    if n < 1e-12:
        tw, tx, ty, tz = 1.0, 0.0, 0.0, 0.0
    else:
        tw, tx, ty, tz = tw / n, tx / n, ty / n, tz / n
    if abs(tx) > _ANTIPARALLEL or abs(ty) > _ANTIPARALLEL:
        return q_sp  # thrust axes opposite: the full attitude (PX4's corner case)
    # tilt * q (quat_multiply's expressions).
    return (tw * w - tx * x - ty * y - tz * z, tw * x + tx * w + ty * z - tz * y,
            tw * y - tx * z + ty * w + tz * x, tw * z + tx * y - ty * x + tz * w)
