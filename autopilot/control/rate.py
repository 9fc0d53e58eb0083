"""Rate control: body-rate error -> normalised torque (PX4's RateControl).

torque = P * e + I * integral(e) - D * d(rate)/dt per body axis, e = rate_sp - rate. The D
term acts on the measured rate, differentiated and low-passed (first order, cutoff set by
`set_derivative_cutoff`), so a step in the setpoint gives no kick. The integrator is limited,
and it stops growing on an axis the mixer reports as saturated in the error's direction.
Torques are normalised: 1 is the torque of a unit differential command on every rotor.
"""

from __future__ import annotations

import math

from autopilot.control.pid import integrate_unless_saturated
from sim.vec3 import Vec3


class RateControl:
    def __init__(self) -> None:
        self._p: Vec3 = (0.0, 0.0, 0.0)
        self._i: Vec3 = (0.0, 0.0, 0.0)
        self._d: Vec3 = (0.0, 0.0, 0.0)
        self._int_lim: Vec3 = (0.0, 0.0, 0.0)
        self._int_bound: Vec3 = (0.0, 0.0, 0.0)
        """Each axis's bound on its integral: the I contribution's limit over the I gain (axes with I > 0)."""
        self._cutoff_hz = math.inf
        self._alpha_dt_s = -1.0
        self._alpha = 1.0
        self._integral = [0.0, 0.0, 0.0]
        self._rate_dot = [0.0, 0.0, 0.0]
        self._last_rate: Vec3 | None = None

    def set_gains(self, p: Vec3, i: Vec3, d: Vec3) -> None:
        self._p, self._i, self._d = p, i, d
        self._bound_integrals()

    def set_integrator_limits(self, limits: Vec3) -> None:
        """Bound of each axis's I contribution (normalised torque)."""
        self._int_lim = limits
        self._bound_integrals()

    def _bound_integrals(self) -> None:
        lim, i = self._int_lim, self._i
        self._int_bound = (lim[0] / i[0] if i[0] > 0.0 else 0.0, lim[1] / i[1] if i[1] > 0.0 else 0.0,
                           lim[2] / i[2] if i[2] > 0.0 else 0.0)

    def set_derivative_cutoff(self, cutoff_hz: float) -> None:
        self._cutoff_hz = cutoff_hz
        self._alpha_dt_s = -1.0  # the filter coefficient is recomputed on the next update

    def reset(self) -> None:
        self._integral = [0.0, 0.0, 0.0]
        self._rate_dot = [0.0, 0.0, 0.0]
        self._last_rate = None

    def update(self, rate_frd_radps: Vec3, rate_sp_frd_radps: Vec3, dt_s: float,
               saturation: Vec3 = (0.0, 0.0, 0.0)) -> Vec3:
        """Normalised torque FRD. saturation per axis: +1 the mixer cut the torque, -1 raised it, 0 neither.
        Written out per axis (no loop, no list): this runs at the physics rate."""
        self._update_rate_dot(rate_frd_radps, dt_s)
        e0 = rate_sp_frd_radps[0] - rate_frd_radps[0]
        e1 = rate_sp_frd_radps[1] - rate_frd_radps[1]
        e2 = rate_sp_frd_radps[2] - rate_frd_radps[2]
        p, i, d, integral, rate_dot, bound = self._p, self._i, self._d, self._integral, self._rate_dot, self._int_bound
        if i[0] > 0.0:
            integral[0] = integrate_unless_saturated(integral[0], e0, dt_s, saturation[0], bound[0])
        if i[1] > 0.0:
            integral[1] = integrate_unless_saturated(integral[1], e1, dt_s, saturation[1], bound[1])
        if i[2] > 0.0:
            integral[2] = integrate_unless_saturated(integral[2], e2, dt_s, saturation[2], bound[2])
        return (p[0] * e0 + i[0] * integral[0] - d[0] * rate_dot[0],
                p[1] * e1 + i[1] * integral[1] - d[1] * rate_dot[1],
                p[2] * e2 + i[2] * integral[2] - d[2] * rate_dot[2])

    def _update_rate_dot(self, rate: Vec3, dt_s: float) -> None:
        last = self._last_rate
        self._last_rate = rate
        if last is None or dt_s <= 0.0:
            return
        if dt_s != self._alpha_dt_s:
            self._alpha_dt_s = dt_s
            self._alpha = 1.0 - math.exp(-2.0 * math.pi * self._cutoff_hz * dt_s)
        alpha, rate_dot = self._alpha, self._rate_dot
        rate_dot[0] += alpha * ((rate[0] - last[0]) / dt_s - rate_dot[0])
        rate_dot[1] += alpha * ((rate[1] - last[1]) / dt_s - rate_dot[1])
        rate_dot[2] += alpha * ((rate[2] - last[2]) / dt_s - rate_dot[2])
