"""Velocity control: velocity error -> acceleration setpoint, with the thrust and tilt limits and anti-windup.

a_sp = a_ff + Kp * e + Ki * integral(e) + Kd * (a_ff - a) per axis, e = vel_sp - vel (the D term is
the rate of the velocity error from the measured acceleration). The output is then limited,
vertical first as PX4 does: each axis to +-acc_max; the vertical acceleration
to what the collective thrust range allows; the horizontal acceleration (norm, direction
kept) to acc_hor_max, to the tilt limit and to the thrust left over after the vertical demand.

acc_hor_max is what keeps a step safe: a larger horizontal demand asks for a tilt change faster
than the rotors' differential authority can turn the body, so the rate loop saturates the mixer
(which then has only its roll/pitch reserve and the collective to share) and the attitude lags so
far behind that the velocity loop overshoots and swings back. An axis whose
output was limited stops integrating in the direction that would push further into the limit
(conditional integration), so the integrators do not wind up.

NED with gravity +g down: the specific force the rotors must produce is a_sp - (0, 0, g).
"""

from __future__ import annotations

import math

from autopilot.control.pid import clamp, integrate_unless_saturated, saturation_sign
from sim import vec3
from sim.vec3 import Vec3


class VelocityControl:
    def __init__(self, gravity_mps2: float) -> None:
        self._g = gravity_mps2
        self._p_xy = self._i_xy = self._d_xy = 0.0
        self._p_z = self._i_z = self._d_z = 0.0
        self._acc_max_mps2 = math.inf
        self._acc_hor_max_mps2 = math.inf
        self._tan_tilt_max = math.inf
        self._force_min_mps2 = 0.0
        self._force_max_mps2 = math.inf
        self._integral: list[float] = [0.0, 0.0, 0.0]

    def set_gains(self, p_xy: float, i_xy: float, d_xy: float, p_z: float, i_z: float, d_z: float) -> None:
        self._p_xy, self._i_xy, self._d_xy = p_xy, i_xy, d_xy
        self._p_z, self._i_z, self._d_z = p_z, i_z, d_z

    def set_limits(self, acc_max_mps2: float, tilt_max_rad: float, specific_force_min_mps2: float,
                   specific_force_max_mps2: float, acc_hor_max_mps2: float = math.inf) -> None:
        """Per-axis acceleration limit, thrust-vector tilt limit, the collective thrust range as
        specific force (thrust / mass, m/s^2), and the limit of the horizontal acceleration's norm."""
        self._acc_max_mps2 = acc_max_mps2
        self._acc_hor_max_mps2 = acc_hor_max_mps2
        self._tan_tilt_max = math.tan(tilt_max_rad)
        self._force_min_mps2, self._force_max_mps2 = specific_force_min_mps2, specific_force_max_mps2

    def reset(self) -> None:
        self._integral = [0.0, 0.0, 0.0]

    @property
    def integral(self) -> Vec3:
        """The integrated velocity error, m per axis."""
        return tuple(self._integral)  # type: ignore[return-value]

    def update(self, vel_ned_mps: Vec3, acc_ned_mps2: Vec3, vel_sp_ned_mps: Vec3, acc_ff_ned_mps2: Vec3,
               dt_s: float) -> Vec3:
        """Acceleration setpoint NED (m/s^2), limited; then integrates the error over dt_s."""
        errors = vec3.sub(vel_sp_ned_mps, vel_ned_mps)
        raw = [self._axis(i, errors[i], acc_ned_mps2[i], acc_ff_ned_mps2[i]) for i in range(3)]
        limited = self._limit(raw)
        for i in range(3):
            self._integral[i] = integrate_unless_saturated(self._integral[i], errors[i], dt_s,
                                                           saturation_sign(raw[i], limited[i]))
        return limited

    def _axis(self, i: int, error: float, acc: float, acc_ff: float) -> float:
        p, ki, d = (self._p_z, self._i_z, self._d_z) if i == 2 else (self._p_xy, self._i_xy, self._d_xy)
        ff = 0.0 if math.isnan(acc_ff) else acc_ff
        return ff + p * error + ki * self._integral[i] + d * (ff - acc)

    def _limit(self, acc: list[float]) -> Vec3:
        g, acc_max = self._g, self._acc_max_mps2
        an, ae, ad = (clamp(a, -acc_max, acc_max) for a in acc)
        # Vertical first: the rotors push up only, within the collective thrust range.
        up_force = clamp(g - ad, self._force_min_mps2, self._force_max_mps2)
        xy_max = min(self._acc_hor_max_mps2, up_force * self._tan_tilt_max,
                     math.sqrt(max(0.0, self._force_max_mps2 ** 2 - up_force ** 2)))
        norm = math.hypot(an, ae)
        if norm > xy_max:
            scale = xy_max / norm
            an, ae = an * scale, ae * scale
        return (an, ae, g - up_force)
