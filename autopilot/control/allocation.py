"""Control allocation: collective thrust and body torques -> four rotor commands in [0, 1].

The effectiveness matrix comes from the vehicle geometry: each rotor's share of the collective
(1/4), and of the roll, pitch and yaw torque normalised so that a torque of 1 is a unit
differential command on every rotor (for the course's Tello this is exactly the course
mixer u1 = T - tx + ty + tz, ...). Its inverse, computed once, is the mixer.

Desaturation, in priority order (PX4 without air mode): roll and pitch are scaled down
together until their spread fits in [0, 1]; the collective is then shifted, as little as
possible, so that roll and pitch fit; yaw gets whatever room is left. The returned saturation
signs tell the rate controller which axes were cut, for its anti-windup.
"""

from __future__ import annotations

import math

import numpy as np

from sim.quadrotor import VehicleParams

Vec3 = tuple[float, float, float]
Rotors = tuple[float, float, float, float]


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
        rp = [roll * r + pitch * p for r, p in zip(self._roll_col, self._pitch_col)]
        spread = max(rp) - min(rp)
        rp_scale = 1.0 / spread if spread > 1.0 else 1.0
        if rp_scale < 1.0:
            rp = [v * rp_scale for v in rp]
        low, high = _room(self._thrust_col, rp)
        collective = min(max(thrust, low), high)
        base = [collective * t + v for t, v in zip(self._thrust_col, rp)]
        yaw_part = [yaw * y for y in self._yaw_col]
        yaw_scale = _fit_scale(base, yaw_part)
        u = (base[0] + yaw_scale * yaw_part[0], base[1] + yaw_scale * yaw_part[1],
             base[2] + yaw_scale * yaw_part[2], base[3] + yaw_scale * yaw_part[3])
        self.saturation = (_sign(roll) if rp_scale < 1.0 else 0.0, _sign(pitch) if rp_scale < 1.0 else 0.0,
                           _sign(yaw) if yaw_scale < 1.0 else 0.0)
        return tuple(min(1.0, max(0.0, v)) for v in u)  # type: ignore[return-value]


def _room(thrust_col: tuple[float, ...], offsets: list[float]) -> tuple[float, float]:
    """The collective range for which every rotor's thrust_col * T + offset stays in [0, 1]."""
    low, high = -math.inf, math.inf
    for t, v in zip(thrust_col, offsets):
        low = max(low, -v / t)
        high = min(high, (1.0 - v) / t)
    return low, high


def _fit_scale(base: list[float], extra: list[float]) -> float:
    """The largest k in [0, 1] keeping every base + k * extra within [0, 1]."""
    k = 1.0
    for b, e in zip(base, extra):
        if e > 0.0 and b + k * e > 1.0:
            k = max(0.0, (1.0 - b) / e)
        elif e < 0.0 and b + k * e < 0.0:
            k = max(0.0, -b / e)
    return k


def _sign(value: float) -> float:
    return 1.0 if value > 0.0 else -1.0 if value < 0.0 else 0.0
