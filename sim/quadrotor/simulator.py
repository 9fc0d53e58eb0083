"""QuadrotorSim: the simulated vehicle: rigid body, rotors and contact, stepped on simulated time.

Physics runs at PHYSICS_RATE_HZ (500 Hz, 2 ms steps) with fixed-step RK4; the caller steps it
with `step(rotor_cmd, 1 / PHYSICS_RATE_HZ)`. Each step: the rotor lag advances under the
command, RK4 integrates the body under the mean rotor output, then the contact model checks
the collision box against the world.

Ground: a landed vehicle is held on its support surface (level, at rest, no sliding) until
its thrust exceeds its weight; a touchdown from above lands it again. A crash (any other
contact, a touchdown faster than MAX_TOUCHDOWN_SPEED_MPS, or one tilted beyond
MAX_TOUCHDOWN_TILT_DEG, which tips the vehicle over) records a CrashEvent and
freezes the vehicle where it hit: from then on only `time_us` advances and the rotors read
zero.

Wind: `set_wind(wind_ned_mps)` sets the air mass's velocity (NED m/s, e.g. from
sim.environment.Wind) that the drag acts on from the next step until it is set again; still
air (the default) leaves every step bit-identical to a simulator without wind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from sim.errors import UserError
from sim.frames import quat_yaw
from sim.quadrotor.contact import Contact, ContactModel
from sim.quadrotor.motors import MotorLag
from sim.quadrotor.params import VehicleParams
from sim.quadrotor.rigid_body import STILL_AIR, BodyConstants, State, rk4_step
from sim.vec3 import Vec3
from sim.world import World, WorldMap

PHYSICS_RATE_HZ = 500
PHYSICS_DT_US = 1_000_000 // PHYSICS_RATE_HZ

Quat = tuple[float, float, float, float]
Rotors = tuple[float, float, float, float]

MAX_TOUCHDOWN_TILT_DEG = 45.0
"""A touchdown tilted further than this from level tips the vehicle over: a crash."""
_MIN_TOUCHDOWN_TILT_COS = math.cos(math.radians(MAX_TOUCHDOWN_TILT_DEG))
_SPAWN_TOLERANCE_M = 1e-3
"""A spawn this close above a support surface starts landed on it."""


class QuadState(NamedTuple):
    """The vehicle's true state at time_us (simulated microseconds since boot).

    pos_ned_m is the centre of the collision box; acc_ned_mps2 is the mean kinematic
    acceleration over the last step; q_wxyz rotates body FRD into NED; rotor_cmd is the
    last command applied, each in [0, 1]. A NamedTuple, not a frozen dataclass: as immutable,
    and a quarter of the cost to build (a frozen dataclass's __init__ sets each field through
    object.__setattr__), which counts at 500 states a simulated second.
    """

    time_us: int
    pos_ned_m: Vec3
    vel_ned_mps: Vec3
    acc_ned_mps2: Vec3
    q_wxyz: Quat
    rate_frd_radps: Vec3
    rotor_cmd: Rotors


@dataclass(frozen=True, slots=True)
class CrashEvent:
    """A crash: when (simulated us), where (NED m, box centre) and what was hit."""

    time_us: int
    pos_ned_m: Vec3
    what: str


class QuadrotorSim:
    """One simulated quadrotor in a world (None: an open floor at down = 0, no walls)."""

    def __init__(self, params: VehicleParams, world: World | WorldMap | None, spawn_ned_m: Vec3,
                 yaw_rad: float = 0.0) -> None:
        self.params = params
        world_map = world.world_map if isinstance(world, World) else world
        self._contact = ContactModel(world_map, params.box_half_extents_m)
        self._body = BodyConstants(params.mass_kg, params.inertia_xx_kgm2, params.inertia_yy_kgm2,
                                   params.inertia_zz_kgm2, params.drag_linear_nspm, params.gravity_mps2)
        self._motors = MotorLag(params.motor_time_constant_s)
        self._mix = _wrench_coefficients(params)
        self._half_down_m = params.box_half_extents_m[2]
        self.time_us = 0
        self.crash: CrashEvent | None = None
        self.landed = False
        self._cmd: Rotors = (0.0, 0.0, 0.0, 0.0)
        self._acc: Vec3 = (0.0, 0.0, 0.0)
        self._state_cache: QuadState | None = None
        self._wind: Vec3 = STILL_AIR
        self._s = _spawn_state(spawn_ned_m, yaw_rad)
        self._place_at_spawn(spawn_ned_m)

    @property
    def state(self) -> QuadState:
        if self._state_cache is None:
            s = self._s
            self._state_cache = QuadState(self.time_us, s[0:3], s[3:6], self._acc, s[6:10], s[10:13],
                                          self._cmd)  # type: ignore[arg-type]
        return self._state_cache

    @property
    def wind_ned_mps(self) -> Vec3:
        return self._wind

    @property
    def rotor_output(self) -> Rotors:
        """Each rotor's normalised thrust now (after its lag; 0 for a failed motor once spun down)."""
        return self._motors.output

    def set_motor_failed(self, index: int, failed: bool) -> None:
        """Motor `index` (0-3) loses its power (PX4's `failure motor off`), or regains it."""
        self._motors.set_failed(index, failed)

    def set_wind(self, wind_ned_mps: Vec3) -> None:
        """The air mass's velocity (NED m/s) the drag acts on from the next step; ValueError unless finite."""
        n, e, d = wind_ned_mps
        if not (math.isfinite(n) and math.isfinite(e) and math.isfinite(d)):
            raise ValueError(f"wind must be three finite NED components in m/s, got {wind_ned_mps!r}")
        self._wind = (n, e, d)

    def step(self, rotor_cmd: Rotors, dt_s: float) -> None:
        """Advance dt_s seconds under rotor_cmd (each clamped to [0, 1]; NaN counts as 0)."""
        if not dt_s > 0.0:
            raise ValueError(f"physics step must be positive, got dt_s = {dt_s}")
        self.time_us += round(dt_s * 1e6)
        self._state_cache = None
        if self.crash is not None:
            return
        c0, c1, c2, c3 = rotor_cmd
        # Comparisons, not min/max calls (this runs 500 times a simulated second): a NaN fails both tests
        # and counts as zero, and so does -0.0.
        self._cmd = (c0 if 0.0 < c0 <= 1.0 else 1.0 if c0 > 1.0 else 0.0,
                     c1 if 0.0 < c1 <= 1.0 else 1.0 if c1 > 1.0 else 0.0,
                     c2 if 0.0 < c2 <= 1.0 else 1.0 if c2 > 1.0 else 0.0,
                     c3 if 0.0 < c3 <= 1.0 else 1.0 if c3 > 1.0 else 0.0)
        u = self._motors.step(self._cmd, dt_s)
        (kf, kx, ky, kz) = self._mix
        thrust_n = kf * (u[0] + u[1] + u[2] + u[3])
        if self.landed:
            if thrust_n <= self.params.weight_n:
                return
            self.landed = False
        old = self._s
        torque = (kx[0] * u[0] + kx[1] * u[1] + kx[2] * u[2] + kx[3] * u[3],
                  ky[0] * u[0] + ky[1] * u[1] + ky[2] * u[2] + ky[3] * u[3],
                  kz[0] * u[0] + kz[1] * u[1] + kz[2] * u[2] + kz[3] * u[3])
        new = rk4_step(old, thrust_n, torque, dt_s, self._body, self._wind)
        inv_dt = 1.0 / dt_s
        self._acc = ((new[3] - old[3]) * inv_dt, (new[4] - old[4]) * inv_dt, (new[5] - old[5]) * inv_dt)
        self._s = new
        speed_mps = math.sqrt(new[3] * new[3] + new[4] * new[4] + new[5] * new[5])
        contact = self._contact.check(new[0:3], speed_mps, old[2] + self._half_down_m)  # type: ignore[arg-type]
        if contact is not None:
            self._resolve(contact)

    def _resolve(self, contact: Contact) -> None:
        s = self._s
        what = contact.crash_what
        # the body's z axis against the vertical: cos(tilt) = 1 - 2 (qx^2 + qy^2)
        tilt_cos = 1.0 - 2.0 * (s[7] * s[7] + s[8] * s[8])
        if what is None and tilt_cos < _MIN_TOUCHDOWN_TILT_COS:
            tilt_deg = math.degrees(math.acos(max(-1.0, tilt_cos)))
            what = f"the ground tilted {tilt_deg:.0f} deg (a touchdown beyond {MAX_TOUCHDOWN_TILT_DEG:g} deg tips over)"
        if what is not None:
            self._crash(what)
        else:
            self._settle(contact.support_down_m)  # type: ignore[arg-type]
        self._acc = (0.0, 0.0, 0.0)

    def collide(self, what: str) -> None:
        """A contact found outside this vehicle's world (another vehicle's box): a crash, unless it crashed already."""
        if self.crash is None:
            self._crash(what)
            self._acc = (0.0, 0.0, 0.0)

    def _crash(self, what: str) -> None:
        s = self._s
        self.crash = CrashEvent(self.time_us, s[0:3], what)  # type: ignore[arg-type]
        self._s = s[0:3] + (0.0, 0.0, 0.0) + s[6:10] + (0.0, 0.0, 0.0)  # type: ignore[assignment]
        self._state_cache = None
        self._cmd = (0.0, 0.0, 0.0, 0.0)
        self._motors.reset()
        self.landed = False

    def _settle(self, support_down_m: float) -> None:
        """Rest on the surface: level at the current heading, no motion."""
        s = self._s
        yaw = quat_yaw(s[6:10])  # type: ignore[arg-type]
        self._s = _spawn_state((s[0], s[1], support_down_m - self._half_down_m), yaw)
        self.landed = True

    def _place_at_spawn(self, spawn_ned_m: Vec3) -> None:
        n, e, d = spawn_ned_m
        bottom = d + self._half_down_m
        contact = self._contact.check((n, e, d), 0.0, bottom - 2.0 * _SPAWN_TOLERANCE_M)
        if contact is None:
            contact = self._contact.check((n, e, d + _SPAWN_TOLERANCE_M), 0.0, bottom - 2.0 * _SPAWN_TOLERANCE_M)
            if contact is None:
                return
        if contact.crash_what is not None:
            raise UserError(f"spawn position NED {tuple(round(v, 3) for v in spawn_ned_m)} m touches "
                            f"{contact.crash_what}: choose a start in free space")
        self._settle(contact.support_down_m)  # type: ignore[arg-type]


def _spawn_state(pos_ned_m: Vec3, yaw_rad: float) -> State:
    half = 0.5 * yaw_rad
    return (float(pos_ned_m[0]), float(pos_ned_m[1]), float(pos_ned_m[2]), 0.0, 0.0, 0.0,
            math.cos(half), 0.0, 0.0, math.sin(half), 0.0, 0.0, 0.0)


def _wrench_coefficients(p: VehicleParams) -> tuple[float, Rotors, Rotors, Rotors]:
    """Thrust (N) per unit command, and roll, pitch, yaw torque (N m) of each rotor per unit command.

    A rotor at (x, y) FRD pushing along -z gives torque r x F = (-y F, x F, 0).
    """
    f = p.rotor_thrust_max_n
    roll = tuple(-y * f for _, y in p.rotor_pos_frd_m)
    pitch = tuple(x * f for x, _ in p.rotor_pos_frd_m)
    yaw = tuple(s * p.rotor_torque_max_nm for s in p.rotor_yaw_sign)
    return f, roll, pitch, yaw  # type: ignore[return-value]
