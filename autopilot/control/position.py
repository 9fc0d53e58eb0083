"""Position control: position error -> velocity setpoint, plus the reference's velocity feed-forward.

vel_sp = vel_ff + Kp * (pos_sp - pos) + Kd * (vel_ff - vel) per axis (the D term is the rate of
the position error, taken from the measured velocity instead of differentiating). An axis
with a NaN position is velocity-controlled: vel_sp = vel_ff there; with neither, 0. The
result is limited to the horizontal speed (norm, direction kept) and the climb and descent
rates. NED: down positive, so climbing is a negative vertical velocity.
"""

from __future__ import annotations

import math

from autopilot.control.pid import clamp
from sim.vec3 import Vec3


class PositionControl:
    def __init__(self) -> None:
        self._p_xy = self._p_z = 0.0
        self._d_xy = self._d_z = 0.0
        self._vel_max_xy_mps = math.inf
        self._vel_max_up_mps = math.inf
        self._vel_max_down_mps = math.inf

    def set_gains(self, p_xy: float, p_z: float, d_xy: float, d_z: float) -> None:
        self._p_xy, self._p_z, self._d_xy, self._d_z = p_xy, p_z, d_xy, d_z

    def set_velocity_limits(self, xy_mps: float, up_mps: float, down_mps: float) -> None:
        self._vel_max_xy_mps, self._vel_max_up_mps, self._vel_max_down_mps = xy_mps, up_mps, down_mps

    def reset(self) -> None:
        """Stateless: nothing to reset (kept for the cascade's uniform interface)."""

    def update(self, pos_ned_m: Vec3, vel_ned_mps: Vec3, pos_sp_ned_m: Vec3, vel_ff_ned_mps: Vec3) -> Vec3:
        """Velocity setpoint NED (m/s) from the position and velocity (NaN-aware setpoints)."""
        vn = self._axis(pos_ned_m[0], vel_ned_mps[0], pos_sp_ned_m[0], vel_ff_ned_mps[0], self._p_xy, self._d_xy)
        ve = self._axis(pos_ned_m[1], vel_ned_mps[1], pos_sp_ned_m[1], vel_ff_ned_mps[1], self._p_xy, self._d_xy)
        vd = self._axis(pos_ned_m[2], vel_ned_mps[2], pos_sp_ned_m[2], vel_ff_ned_mps[2], self._p_z, self._d_z)
        speed_xy = math.hypot(vn, ve)
        if speed_xy > self._vel_max_xy_mps:
            scale = self._vel_max_xy_mps / speed_xy
            vn, ve = vn * scale, ve * scale
        return (vn, ve, clamp(vd, -self._vel_max_up_mps, self._vel_max_down_mps))

    @staticmethod
    def _axis(pos: float, vel: float, pos_sp: float, vel_ff: float, p: float, d: float) -> float:
        ff = 0.0 if math.isnan(vel_ff) else vel_ff
        if math.isnan(pos_sp):
            return ff
        return ff + p * (pos_sp - pos) + d * (ff - vel)
