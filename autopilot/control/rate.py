"""Rate control: body-rate error -> normalised torque (PX4's RateControl).

torque = P * e + I * integral(e) - D * d(rate)/dt per body axis, e = rate_sp - rate. The D
term acts on the measured rate, differentiated and low-passed (first order, cutoff set by
`set_derivative_cutoff`), so a step in the setpoint gives no kick. The integrator is limited,
and it stops growing on an axis the mixer reports as saturated in the error's direction.
Torques are normalised: 1 is the torque of a unit differential command on every rotor.
"""

from __future__ import annotations

import math

from autopilot.control.pid import clamp, integrate_unless_saturated
from sim.vec3 import Vec3


class RateControl:
    def __init__(self) -> None:
        self._p: Vec3 = (0.0, 0.0, 0.0)
        self._i: Vec3 = (0.0, 0.0, 0.0)
        self._d: Vec3 = (0.0, 0.0, 0.0)
        self._int_lim: Vec3 = (0.0, 0.0, 0.0)
        self._cutoff_hz = math.inf
        self._alpha_dt_s = -1.0
        self._alpha = 1.0
        self._integral = [0.0, 0.0, 0.0]
        self._rate_dot = [0.0, 0.0, 0.0]
        self._last_rate: Vec3 | None = None

    def set_gains(self, p: Vec3, i: Vec3, d: Vec3) -> None:
        self._p, self._i, self._d = p, i, d

    def set_integrator_limits(self, limits: Vec3) -> None:
        """Bound of each axis's I contribution (normalised torque)."""
        self._int_lim = limits

    def set_derivative_cutoff(self, cutoff_hz: float) -> None:
        self._cutoff_hz = cutoff_hz
        self._alpha_dt_s = -1.0  # the filter coefficient is recomputed on the next update

    def reset(self) -> None:
        self._integral = [0.0, 0.0, 0.0]
        self._rate_dot = [0.0, 0.0, 0.0]
        self._last_rate = None

    def update(self, rate_frd_radps: Vec3, rate_sp_frd_radps: Vec3, dt_s: float,
               saturation: Vec3 = (0.0, 0.0, 0.0)) -> Vec3:
        """Normalised torque FRD. saturation per axis: +1 the mixer cut the torque, -1 raised it, 0 neither."""
        self._update_rate_dot(rate_frd_radps, dt_s)
        out = []
        for axis in range(3):
            error = rate_sp_frd_radps[axis] - rate_frd_radps[axis]
            ki = self._i[axis]
            if ki > 0.0:
                bound = self._int_lim[axis] / ki
                grown = integrate_unless_saturated(self._integral[axis], error, dt_s, saturation[axis])
                self._integral[axis] = clamp(grown, -bound, bound)
            out.append(self._p[axis] * error + ki * self._integral[axis] - self._d[axis] * self._rate_dot[axis])
        return (out[0], out[1], out[2])

    def _update_rate_dot(self, rate: Vec3, dt_s: float) -> None:
        last = self._last_rate
        self._last_rate = rate
        if last is None or dt_s <= 0.0:
            return
        if dt_s != self._alpha_dt_s:
            self._alpha_dt_s = dt_s
            self._alpha = 1.0 - math.exp(-2.0 * math.pi * self._cutoff_hz * dt_s)
        alpha = self._alpha
        for axis in range(3):
            raw = (rate[axis] - last[axis]) / dt_s
            self._rate_dot[axis] += alpha * (raw - self._rate_dot[axis])
