"""Scalar PID pieces shared by the cascade's stages: clamping and a conditional-integration step."""

from __future__ import annotations

import math


def clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def integrate_unless_saturated(integral: float, error: float, dt_s: float, saturated_sign: float,
                               bound: float = math.inf) -> float:
    """integral + error * dt_s, except when the output is saturated (saturated_sign = +1 high, -1 low, 0 not)
    and the error would push it further into the limit: anti-reset windup by conditional integration. Either
    way the result is held within [-bound, bound] (written out, not `clamp`: the rate loop runs it per axis at
    the physics rate)."""
    value = integral if saturated_sign * error > 0.0 else integral + error * dt_s
    return -bound if value < -bound else bound if value > bound else value


def saturation_sign(unlimited: float, limited: float) -> float:
    """+1 if the limit cut the value down, -1 if it raised it, 0 if it passed unchanged."""
    return 1.0 if unlimited > limited else -1.0 if unlimited < limited else 0.0
