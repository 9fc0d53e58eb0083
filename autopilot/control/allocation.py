"""Control allocation: collective thrust and body torques -> four rotor commands in [0, 1].

The effectiveness matrix comes from the vehicle geometry: each rotor's share of the collective
(1/4), and of the roll, pitch and yaw torque normalised so that a torque of 1 is a unit
differential command on every rotor (for the course's Tello this is exactly the course
mixer u1 = T - tx + ty + tz, ...). Its inverse, computed once, is the mixer.

Desaturation, in priority order: roll and pitch (scaled together, so the torque keeps its
direction) up to a reserved share of the rotor range, RESERVED_SPREAD; then the collective
thrust as commanded; then the rest of roll and pitch; yaw gets whatever room is left. The
returned saturation signs tell the rate controller which axes were cut, for its anti-windup.

Why the collective comes before full roll and pitch: on a vehicle with little differential
authority (the course's tello turns at most about 3.4 rad/s^2) the rate loop saturates the
mixer in every large attitude change, and a mixer that lets roll and pitch take the whole range
pins the collective at mid-range whatever thrust was asked for, so a tilted vehicle that asked
for full thrust got half and fell. The reserve keeps the vehicle able to level itself at any
thrust, as PX4's priority of roll and pitch over thrust does at its limits.
"""

from __future__ import annotations

import numpy as np

from sim.quadrotor import VehicleParams
from sim.vec3 import Vec3

Rotors = tuple[float, float, float, float]

RESERVED_SPREAD = 0.5
"""The spread of rotor commands (max - min, of the full range 1) roll and pitch get before the collective."""

LIMIT_ROUNDING = 1e-12
"""How far past 0 or 1 a rotor command may land from floating-point rounding alone and still count as on its
limit: a command that exactly reaches a rotor's limit (thrust 0.3 with roll, pitch and yaw 0.1 on an X
frame puts one rotor at exactly 0) is reachable, not saturated; the final clamp absorbs the rounding."""


_UNSATURATED: Vec3 = (0.0, 0.0, 0.0)


class ControlAllocator:
    def __init__(self, vehicle: VehicleParams) -> None:
        lever_roll = np.array([-y for _, y in vehicle.rotor_pos_frd_m])
        lever_pitch = np.array([x for x, _ in vehicle.rotor_pos_frd_m])
        effectiveness = np.vstack([
            np.full(4, 0.25),
            lever_roll / np.abs(lever_roll).sum(),
            lever_pitch / np.abs(lever_pitch).sum(),
            np.array(vehicle.rotor_yaw_sign, dtype=float) / 4.0,
        ])
        mixer = np.linalg.inv(effectiveness)
        self._thrust_col = tuple(float(v) for v in mixer[:, 0])
        self._roll_col = tuple(float(v) for v in mixer[:, 1])
        self._pitch_col = tuple(float(v) for v in mixer[:, 2])
        self._yaw_col = tuple(float(v) for v in mixer[:, 3])
        self.saturation: Vec3 = (0.0, 0.0, 0.0)

    def allocate(self, thrust: float, torque: Vec3) -> Rotors:
        """Rotor commands for normalised collective thrust and torque; sets `saturation` (+1 cut, -1 raised, 0)."""
        roll, pitch, yaw = torque
        r, p = self._roll_col, self._pitch_col
        rp = (roll * r[0] + pitch * p[0], roll * r[1] + pitch * p[1],
              roll * r[2] + pitch * p[2], roll * r[3] + pitch * p[3])
        # max, min and their nesting written as the comparisons they make, in their order (so every tie and NaN
        # goes as with the builtins): this runs at the physics rate, and the calls cost more than the rest.
        r0, r1, r2, r3 = rp
        top = r1 if r1 > r0 else r0
        top = r2 if r2 > top else top
        bottom = r1 if r1 < r0 else r0
        bottom = r2 if r2 < bottom else bottom
        spread = (r3 if r3 > top else top) - (r3 if r3 < bottom else bottom)
        share = 1.0 if spread <= RESERVED_SPREAD else RESERVED_SPREAD / spread
        reserved = (r0 * share, r1 * share, r2 * share, r3 * share)
        t = self._thrust_col
        # The collective range that keeps every rotor's t_i * T + reserved_i in [0, 1] (t_i > 0).
        low = max(-reserved[0] / t[0], -reserved[1] / t[1], -reserved[2] / t[2], -reserved[3] / t[3])
        high = min((1.0 - reserved[0]) / t[0], (1.0 - reserved[1]) / t[1], (1.0 - reserved[2]) / t[2],
                   (1.0 - reserved[3]) / t[3])
        collective = low if low > thrust else thrust
        collective = high if high < collective else collective
        base = (collective * t[0] + reserved[0], collective * t[1] + reserved[1],
                collective * t[2] + reserved[2], collective * t[3] + reserved[3])
        k_rp = 1.0
        if share < 1.0:
            rest = (rp[0] - reserved[0], rp[1] - reserved[1], rp[2] - reserved[2], rp[3] - reserved[3])
            k_rp = _fit_scale(base, rest)
            base = (base[0] + k_rp * rest[0], base[1] + k_rp * rest[1], base[2] + k_rp * rest[2],
                    base[3] + k_rp * rest[3])
        y = self._yaw_col
        extra = (yaw * y[0], yaw * y[1], yaw * y[2], yaw * y[3])
        k = _fit_scale(base, extra)
        if k_rp < 1.0 or k < 1.0:
            rp_saturated = k_rp < 1.0
            self.saturation = (_sign(roll) if rp_saturated else 0.0, _sign(pitch) if rp_saturated else 0.0,
                               _sign(yaw) if k < 1.0 else 0.0)
        else:
            self.saturation = _UNSATURATED
        u0, u1, u2, u3 = base[0] + k * extra[0], base[1] + k * extra[1], base[2] + k * extra[2], base[3] + k * extra[3]
        # Clamped to [0, 1] against rounding at the limits; comparisons, not calls (this runs at the physics rate).
        return (0.0 if u0 < 0.0 else 1.0 if u0 > 1.0 else u0, 0.0 if u1 < 0.0 else 1.0 if u1 > 1.0 else u1,
                0.0 if u2 < 0.0 else 1.0 if u2 > 1.0 else u2, 0.0 if u3 < 0.0 else 1.0 if u3 > 1.0 else u3)


def _fit_scale(base: Rotors, extra: Rotors) -> float:
    """The largest k in [0, 1] keeping every base + k * extra within [0, 1]."""
    low, high = -LIMIT_ROUNDING, 1.0 + LIMIT_ROUNDING
    if (low <= base[0] + extra[0] <= high and low <= base[1] + extra[1] <= high
            and low <= base[2] + extra[2] <= high and low <= base[3] + extra[3] <= high):
        return 1.0  # all of it fits, as on most steps: the loop would keep k at 1 (checked every physics step)
    k = 1.0
    for b, e in zip(base, extra, strict=True):
        if e > 0.0 and b + k * e > 1.0 + LIMIT_ROUNDING:
            k = max(0.0, (1.0 - b) / e)
        elif e < 0.0 and b + k * e < -LIMIT_ROUNDING:
            k = max(0.0, -b / e)
    return k


def _sign(value: float) -> float:
    return 1.0 if value > 0.0 else -1.0 if value < 0.0 else 0.0
