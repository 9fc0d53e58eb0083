"""Rotor dynamics: a first-order lag from the normalised command to the rotor's output.

Each rotor's output u (normalised thrust, [0, 1]) follows du/dt = (cmd - u) / tau with the
command held over a physics step. The step is solved exactly, and the rigid body is driven
by the mean output over the step, so the thrust impulse of the step is exact as well.
tau = 0 makes the rotors instantaneous, as in the course starter.

A failed motor (`set_failed`, PX4's `failure motor off`) gets no power: its command reads 0,
so its rotor spins down along the same lag and then gives no thrust.
"""

from __future__ import annotations

import math


class MotorLag:
    """Four first-order rotor lags with time constant `time_constant_s` (0 = no lag)."""

    __slots__ = ("_tau_s", "_dt_s", "_decay", "_mean_gain", "output", "failed", "_any_failed")

    def __init__(self, time_constant_s: float) -> None:
        self._tau_s = time_constant_s
        self._dt_s = -1.0
        self._decay = 0.0
        self._mean_gain = 0.0
        self.output: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
        self.failed: tuple[bool, bool, bool, bool] = (False, False, False, False)
        self._any_failed = False  # read every physics step: one attribute, not any() over the four

    def set_failed(self, index: int, failed: bool) -> None:
        """Motor `index` (0-3, PX4's order) loses (or regains) its power; IndexError for another index."""
        flags = list(self.failed)
        flags[index] = failed
        self.failed = (flags[0], flags[1], flags[2], flags[3])
        self._any_failed = any(self.failed)

    def reset(self, output: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)) -> None:
        self.output = output

    def step(self, cmd: tuple[float, float, float, float], dt_s: float) -> tuple[float, float, float, float]:
        """Advance by dt_s under `cmd`; returns the mean output over the step."""
        if self._any_failed:
            f = self.failed
            cmd = (0.0 if f[0] else cmd[0], 0.0 if f[1] else cmd[1], 0.0 if f[2] else cmd[2], 0.0 if f[3] else cmd[3])
        if self._tau_s <= 0.0:
            self.output = cmd
            return cmd
        if dt_s != self._dt_s:
            self._dt_s = dt_s
            self._decay = math.exp(-dt_s / self._tau_s)
            # Mean of the exponential approach over the step, as a fraction of the initial gap.
            self._mean_gain = self._tau_s / dt_s * (1.0 - self._decay)
        decay, mean_gain = self._decay, self._mean_gain
        u0, u1, u2, u3 = self.output
        c0, c1, c2, c3 = cmd
        d0, d1, d2, d3 = u0 - c0, u1 - c1, u2 - c2, u3 - c3
        self.output = (c0 + d0 * decay, c1 + d1 * decay, c2 + d2 * decay, c3 + d3 * decay)
        return (c0 + d0 * mean_gain, c1 + d1 * mean_gain, c2 + d2 * mean_gain, c3 + d3 * mean_gain)
