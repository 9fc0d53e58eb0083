"""Attitude control: quaternion error -> body-rate setpoint (a simplified PX4 AttitudeControl).

q_err = q^-1 * q_sp, taken the short way round (w >= 0), and rate_sp = 2 * P * q_err.xyz per
body axis: for small errors that is P times the angle error, so 1 / P is the time constant
(the seed paper's tau = 0.8 s is P = 1.25; its yaw weight 0.4 is a yaw P of 0.4 / tau). A
yaw-rate feed-forward about the world's down axis is added in body axes, then each axis is
limited to its maximum rate. Brescianini, Hehn and D'Andrea, "Nonlinear quadrocopter
attitude control", ETH Zurich 2013, is the method PX4 cites.
"""

from __future__ import annotations

import math

from autopilot.control.pid import clamp
from sim.frames import quat_conjugate, quat_multiply

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


class AttitudeControl:
    def __init__(self) -> None:
        self._p: Vec3 = (0.0, 0.0, 0.0)
        self._rate_max: Vec3 = (math.inf, math.inf, math.inf)

    def set_gains(self, p_roll: float, p_pitch: float, p_yaw: float) -> None:
        self._p = (p_roll, p_pitch, p_yaw)

    def set_rate_limits(self, roll_radps: float, pitch_radps: float, yaw_radps: float) -> None:
        self._rate_max = (roll_radps, pitch_radps, yaw_radps)

    def reset(self) -> None:
        """Stateless: nothing to reset (kept for the cascade's uniform interface)."""

    def update(self, q_wxyz: Quat, q_sp_wxyz: Quat, yawspeed_ff_radps: float = 0.0) -> Vec3:
        """Body-rate setpoint FRD (rad/s)."""
        ew, ex, ey, ez = quat_multiply(quat_conjugate(q_wxyz), q_sp_wxyz)
        sign = 2.0 if ew >= 0.0 else -2.0
        rates = [sign * p * e for p, e in zip(self._p, (ex, ey, ez))]
        if yawspeed_ff_radps:
            # The world's down axis seen in the body frame: third row of R(q).
            w, x, y, z = q_wxyz
            rates[0] += yawspeed_ff_radps * 2.0 * (x * z - w * y)
            rates[1] += yawspeed_ff_radps * 2.0 * (y * z + w * x)
            rates[2] += yawspeed_ff_radps * (1.0 - 2.0 * (x * x + y * y))
        m = self._rate_max
        return (clamp(rates[0], -m[0], m[0]), clamp(rates[1], -m[1], m[1]), clamp(rates[2], -m[2], m[2]))
