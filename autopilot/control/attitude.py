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
from sim.frames import quat_conjugate, quat_multiply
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
        """Body-rate setpoint FRD (rad/s)."""
        reduced = _reduced(q_wxyz, q_sp_wxyz)
        ew, ex, ey, ez = quat_multiply(quat_conjugate(q_wxyz), reduced)  # the tilt error, body frame
        sign = 2.0 if ew >= 0.0 else -2.0
        p = self._p
        rates = [sign * p[0] * ex, sign * p[1] * ey, sign * p[2] * ez]
        mw, _, _, mz = quat_multiply(quat_conjugate(reduced), q_sp_wxyz)  # the heading error about the thrust axis
        if mw < 0.0:  # the short way round
            mw, mz = -mw, -mz
        # PX4's law: yaw_w of the half angle, then the error quaternion's imaginary part, 2 sin(yaw_w * angle / 2)
        rates[2] += self._p[2] * 2.0 * math.sin(self._yaw_weight * math.asin(clamp(mz, -1.0, 1.0)))
        if yawspeed_ff_radps:
            # The world's down axis seen in the body frame: third row of R(q).
            w, x, y, z = q_wxyz
            rates[0] += yawspeed_ff_radps * 2.0 * (x * z - w * y)
            rates[1] += yawspeed_ff_radps * 2.0 * (y * z + w * x)
            rates[2] += yawspeed_ff_radps * (1.0 - 2.0 * (x * x + y * y))
        m = self._rate_max
        return (clamp(rates[0], -m[0], m[0]), clamp(rates[1], -m[1], m[1]), clamp(rates[2], -m[2], m[2]))


def _reduced(q: Quat, q_sp: Quat) -> Quat:
    """The attitude with the setpoint's thrust axis reached from q by the shortest rotation (heading ignored)."""
    ez, ez_sp = _body_z(q), _body_z(q_sp)
    cross = (ez[1] * ez_sp[2] - ez[2] * ez_sp[1], ez[2] * ez_sp[0] - ez[0] * ez_sp[2],
             ez[0] * ez_sp[1] - ez[1] * ez_sp[0])
    dot = ez[0] * ez_sp[0] + ez[1] * ez_sp[1] + ez[2] * ez_sp[2]
    tilt = _normalised((1.0 + dot, *cross))  # world frame
    if abs(tilt[1]) > _ANTIPARALLEL or abs(tilt[2]) > _ANTIPARALLEL:
        return q_sp  # thrust axes opposite: the full attitude (PX4's corner case)
    return quat_multiply(tilt, q)


def _body_z(q: Quat) -> Vec3:
    """The body z axis in the world frame: third column of R(q)."""
    w, x, y, z = q
    return (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))


def _normalised(q: Quat) -> Quat:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n < 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
