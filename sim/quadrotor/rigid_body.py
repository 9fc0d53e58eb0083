"""Rigid-body quadrotor equations of motion and a fixed-step RK4 integrator, on plain floats.

State (13 floats): position NED (m), velocity NED (m/s), attitude quaternion (w, x, y, z)
rotating body FRD into NED, body rates FRD (rad/s). Inputs held over a step: collective
thrust (N, along body -z), body torque FRD (N m) and the wind (the air mass's velocity, NED
m/s). Forces: gravity, thrust, linear drag -c * (v - wind) on the air-relative velocity.
Inertia is diagonal. In still air v - 0.0 is v exactly: every bit as without wind. Plain
floats and the math module, because numpy costs about a microsecond per call on vectors this
small and this runs 500 times per simulated second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.vec3 import ZERO, Vec3

State = tuple[float, float, float, float, float, float, float, float, float, float, float, float, float]


@dataclass(frozen=True, slots=True)
class BodyConstants:
    """Mass (kg), diagonal inertia (kg m^2), linear drag (N per m/s), gravity (m/s^2)."""

    mass_kg: float
    inertia_xx_kgm2: float
    inertia_yy_kgm2: float
    inertia_zz_kgm2: float
    drag_linear_nspm: float
    gravity_mps2: float


STILL_AIR: Vec3 = ZERO


def derivative(s: State, thrust_n: float, tx: float, ty: float, tz: float, c: BodyConstants,
               wind_ned_mps: Vec3 = STILL_AIR) -> State:
    """d(state)/dt under thrust (N), body torque (tx, ty, tz) in N m and the wind (NED m/s)."""
    return _derivative(s[3], s[4], s[5], s[6], s[7], s[8], s[9], s[10], s[11], s[12], thrust_n, tx, ty, tz, c,
                       wind_ned_mps)


def _derivative(vn: float, ve: float, vd: float, qw: float, qx: float, qy: float, qz: float,
                p: float, q: float, r: float, thrust_n: float, tx: float, ty: float, tz: float,
                c: BodyConstants, wind: Vec3) -> State:
    # Position does not enter the derivative, so the RK4 stages pass only velocity, attitude and rates.
    inv_m = 1.0 / c.mass_kg
    # Body -z axis in NED (third column of R(q), negated) times the thrust.
    a_thrust = -thrust_n * inv_m
    fx = a_thrust * 2.0 * (qx * qz + qw * qy)
    fy = a_thrust * 2.0 * (qy * qz - qw * qx)
    fz = a_thrust * (1.0 - 2.0 * (qx * qx + qy * qy))
    drag = c.drag_linear_nspm * inv_m
    ixx, iyy, izz = c.inertia_xx_kgm2, c.inertia_yy_kgm2, c.inertia_zz_kgm2
    return (
        vn, ve, vd,
        fx - drag * (vn - wind[0]), fy - drag * (ve - wind[1]), fz - drag * (vd - wind[2]) + c.gravity_mps2,
        0.5 * (-qx * p - qy * q - qz * r),
        0.5 * (qw * p + qy * r - qz * q),
        0.5 * (qw * q + qz * p - qx * r),
        0.5 * (qw * r + qx * q - qy * p),
        (tx - (izz - iyy) * q * r) / ixx,
        (ty - (ixx - izz) * r * p) / iyy,
        (tz - (iyy - ixx) * p * q) / izz,
    )


def _stage(s: State, h: float, k: State, thrust_n: float, tx: float, ty: float, tz: float, c: BodyConstants,
           wind: Vec3) -> State:
    """The derivative at s + h * k."""
    return _derivative(s[3] + h * k[3], s[4] + h * k[4], s[5] + h * k[5], s[6] + h * k[6], s[7] + h * k[7],
                       s[8] + h * k[8], s[9] + h * k[9], s[10] + h * k[10], s[11] + h * k[11], s[12] + h * k[12],
                       thrust_n, tx, ty, tz, c, wind)


def rk4_step(s: State, thrust_n: float, torque_frd_nm: Vec3, dt_s: float,
             c: BodyConstants, wind_ned_mps: Vec3 = STILL_AIR) -> State:
    """One classical RK4 step of length dt_s with the inputs (and the wind) held; the quaternion is renormalised."""
    tx, ty, tz = torque_frd_nm
    h2 = 0.5 * dt_s
    w = wind_ned_mps
    k1 = derivative(s, thrust_n, tx, ty, tz, c, w)
    k2 = _stage(s, h2, k1, thrust_n, tx, ty, tz, c, w)
    k3 = _stage(s, h2, k2, thrust_n, tx, ty, tz, c, w)
    k4 = _stage(s, dt_s, k3, thrust_n, tx, ty, tz, c, w)
    h6 = dt_s / 6.0
    out = [x + h6 * (a + 2.0 * (b + e) + f) for x, a, b, e, f in zip(s, k1, k2, k3, k4, strict=True)]
    qw, qx, qy, qz = out[6:10]
    inv_norm = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    out[6:10] = (qw * inv_norm, qx * inv_norm, qy * inv_norm, qz * inv_norm)
    return tuple(out)  # type: ignore[return-value]
