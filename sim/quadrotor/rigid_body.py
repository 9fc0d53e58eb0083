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


def _derivative(vn: float, ve: float, vd: float, qw: float, qx: float, qy: float, qz: float,
                p: float, q: float, r: float, a_thrust: float, drag: float, tx: float, ty: float, tz: float,
                c: BodyConstants, wind: Vec3) -> State:
    """d(state)/dt, with the thrust (a_thrust, m/s^2 along body -z) and the drag (per second) per unit mass,
    which are the same for every RK4 stage of a step."""
    # Position does not enter the derivative, so the RK4 stages pass only velocity, attitude and rates.
    # Body -z axis in NED (third column of R(q), negated) times the thrust.
    fx = a_thrust * 2.0 * (qx * qz + qw * qy)
    fy = a_thrust * 2.0 * (qy * qz - qw * qx)
    fz = a_thrust * (1.0 - 2.0 * (qx * qx + qy * qy))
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


def rk4_step(s: State, thrust_n: float, torque_frd_nm: Vec3, dt_s: float,
             c: BodyConstants, wind_ned_mps: Vec3 = STILL_AIR) -> State:
    """One classical RK4 step of length dt_s with the inputs (and the wind) held; the quaternion is renormalised.

    The stages and the final sum are written out per state (no loops, slices or intermediate state
    tuples): this runs 500 times a simulated second. Each term is the same expression, in the same
    order, as the textbook form x + dt/6 (k1 + 2 (k2 + k3) + k4)."""
    tx, ty, tz = torque_frd_nm
    h2 = 0.5 * dt_s
    w = wind_ned_mps
    d = _derivative
    inv_m = 1.0 / c.mass_kg
    at, dr = -thrust_n * inv_m, c.drag_linear_nspm * inv_m
    _, _, _, vn, ve, vd, qw, qx, qy, qz, p, q, r = s
    a = d(vn, ve, vd, qw, qx, qy, qz, p, q, r, at, dr, tx, ty, tz, c, w)
    b = d(vn + h2 * a[3], ve + h2 * a[4], vd + h2 * a[5], qw + h2 * a[6], qx + h2 * a[7], qy + h2 * a[8],
          qz + h2 * a[9], p + h2 * a[10], q + h2 * a[11], r + h2 * a[12], at, dr, tx, ty, tz, c, w)
    e = d(vn + h2 * b[3], ve + h2 * b[4], vd + h2 * b[5], qw + h2 * b[6], qx + h2 * b[7], qy + h2 * b[8],
          qz + h2 * b[9], p + h2 * b[10], q + h2 * b[11], r + h2 * b[12], at, dr, tx, ty, tz, c, w)
    f = d(vn + dt_s * e[3], ve + dt_s * e[4], vd + dt_s * e[5], qw + dt_s * e[6], qx + dt_s * e[7],
          qy + dt_s * e[8], qz + dt_s * e[9], p + dt_s * e[10], q + dt_s * e[11], r + dt_s * e[12],
          at, dr, tx, ty, tz, c, w)
    h6 = dt_s / 6.0
    nw = qw + h6 * (a[6] + 2.0 * (b[6] + e[6]) + f[6])
    nx = qx + h6 * (a[7] + 2.0 * (b[7] + e[7]) + f[7])
    ny = qy + h6 * (a[8] + 2.0 * (b[8] + e[8]) + f[8])
    nz = qz + h6 * (a[9] + 2.0 * (b[9] + e[9]) + f[9])
    inv_norm = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    return (s[0] + h6 * (a[0] + 2.0 * (b[0] + e[0]) + f[0]), s[1] + h6 * (a[1] + 2.0 * (b[1] + e[1]) + f[1]),
            s[2] + h6 * (a[2] + 2.0 * (b[2] + e[2]) + f[2]),
            vn + h6 * (a[3] + 2.0 * (b[3] + e[3]) + f[3]), ve + h6 * (a[4] + 2.0 * (b[4] + e[4]) + f[4]),
            vd + h6 * (a[5] + 2.0 * (b[5] + e[5]) + f[5]),
            nw * inv_norm, nx * inv_norm, ny * inv_norm, nz * inv_norm,
            p + h6 * (a[10] + 2.0 * (b[10] + e[10]) + f[10]), q + h6 * (a[11] + 2.0 * (b[11] + e[11]) + f[11]),
            r + h6 * (a[12] + 2.0 * (b[12] + e[12]) + f[12]))
