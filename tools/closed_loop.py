"""Analytic reference trajectories and the closed loop that tracks them, for tests and benchmarks.

A figure-eight and a climbing helix at a cruise speed and a peak acceleration (the seed
paper's 2 m/s and 1 m/s^2 by default). Each starts at rest: its phase speeds up along a
smoothstep over `ramp_s`, so the vehicle can start hovering at the first point. The setpoints
carry position, velocity and acceleration feed-forward, NED metres, yaw 0.

`track` flies any reference (these, or a planner's trajectory) with the real dynamics, contact
and the full cascade, free-running on simulated time, and measures the position error at
every physics step. An optional observer stands between the simulator and the controller
(wind, sensors and an estimator): the controller then flies on what it returns.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.flight_control import ControlledState, FlightControl
from autopilot.params import ParamStore
from sim import vec3
from sim.frames import enu_to_ned, ned_to_enu
from sim.quadrotor import PHYSICS_DT_US, CrashEvent, QuadrotorSim, VehicleParams
from sim.vec3 import Vec3
from sim.world import World

_Derivatives = tuple[Vec3, Vec3, Vec3]  # a path point and its first two derivatives in the phase


@dataclass(frozen=True, slots=True)
class ReferenceTrajectory:
    """A closed path p(phi), phi in [0, 2 pi), flown at phase rate omega_radps after a smooth start."""

    name: str
    centre_ned_m: Vec3
    size_m: float
    omega_radps: float
    climb_mps: float
    ramp_s: float

    @property
    def duration_s(self) -> float:
        """The ramp plus one full lap."""
        return self.ramp_s + 2.0 * math.pi / self.omega_radps

    def setpoint(self, t_s: float) -> TrajectorySetpoint:
        phi, phi_dot, phi_ddot = self._phase(t_s)
        (p, dp, ddp) = self._path(phi)
        pos = vec3.add(self.centre_ned_m, p)
        vel = vec3.scale(dp, phi_dot)
        acc = vec3.add(vec3.scale(ddp, phi_dot * phi_dot), vec3.scale(dp, phi_ddot))
        return TrajectorySetpoint(pos, vel, acc, 0.0, 0.0)

    def _phase(self, t_s: float) -> tuple[float, float, float]:
        """phi, dphi/dt, d2phi/dt2: the phase rate rises from 0 to omega along a smoothstep over ramp_s."""
        w, ramp = self.omega_radps, self.ramp_s
        if t_s >= ramp:
            return w * (0.5 * ramp + (t_s - ramp)), w, 0.0
        tau = max(t_s, 0.0) / ramp
        return w * ramp * (tau**3 - 0.5 * tau**4), w * (3.0 * tau**2 - 2.0 * tau**3), w * 6.0 * tau * (1.0 - tau) / ramp

    def _path(self, phi: float) -> _Derivatives:
        a, s, c = self.size_m, math.sin(phi), math.cos(phi)
        climb = -self.climb_mps / self.omega_radps  # metres of height per radian, NED down negative
        if self.name == "figure_eight":
            s2, c2 = math.sin(2.0 * phi), math.cos(2.0 * phi)
            return (a * s, 0.5 * a * s2, 0.0), (a * c, a * c2, 0.0), (-a * s, -2.0 * a * s2, 0.0)
        return (a * (c - 1.0), a * s, climb * phi), (-a * s, a * c, climb), (-a * c, -a * s, 0.0)


def figure_eight(speed_mps: float = 2.0, acc_mps2: float = 1.0, centre_ned_m: Vec3 = (0.0, 0.0, -2.0),
                 ramp_s: float = 4.0) -> ReferenceTrajectory:
    """A horizontal figure-eight (x = A sin phi, y = A/2 sin 2 phi) with peak speed and acceleration as given."""
    # Peak speed A w sqrt(2) at the crossing; peak acceleration 2.12 A w^2 near the loops' ends.
    peak_acc_per_a_w2 = max(math.hypot(math.sin(p), 2.0 * math.sin(2.0 * p)) for p in _grid())
    omega = acc_mps2 * math.sqrt(2.0) / (peak_acc_per_a_w2 * speed_mps)
    return ReferenceTrajectory("figure_eight", centre_ned_m, speed_mps / (omega * math.sqrt(2.0)), omega, 0.0, ramp_s)


def climbing_helix(speed_mps: float = 2.0, acc_mps2: float = 1.0, climb_mps: float = 0.5,
                   centre_ned_m: Vec3 = (0.0, 0.0, -1.0), ramp_s: float = 4.0) -> ReferenceTrajectory:
    """One turn of a helix climbing at climb_mps, total speed speed_mps and centripetal acceleration acc_mps2."""
    horizontal = math.sqrt(speed_mps ** 2 - climb_mps ** 2)
    omega = acc_mps2 / horizontal
    return ReferenceTrajectory("climbing_helix", centre_ned_m, horizontal / omega, omega, climb_mps, ramp_s)


def _grid(count: int = 2000) -> list[float]:
    return [2.0 * math.pi * i / count for i in range(count)]


class SampledReference:
    """A sampled trajectory (a planner's: times s, ENU positions m, velocities m/s, accelerations m/s^2,
    arrays (N,) and (N, 3)) as NED TrajectorySetpoints, linearly interpolated between samples."""

    def __init__(
        self, t_s: np.ndarray, pos_enu_m: np.ndarray, vel_enu_mps: np.ndarray, acc_enu_mps2: np.ndarray
    ) -> None:
        self._t = [float(t) for t in t_s]
        self._rows = [[tuple(map(float, row)) for row in enu_to_ned(np.asarray(a, dtype=float))]
                      for a in (pos_enu_m, vel_enu_mps, acc_enu_mps2)]

    @property
    def duration_s(self) -> float:
        return self._t[-1]

    def setpoint(self, t_s: float) -> TrajectorySetpoint:
        i = min(max(bisect.bisect_right(self._t, t_s) - 1, 0), len(self._t) - 2)
        f = min(max((t_s - self._t[i]) / (self._t[i + 1] - self._t[i]), 0.0), 1.0)
        pos, vel, acc = (vec3.lerp(rows[i], rows[i + 1], f) for rows in self._rows)
        return TrajectorySetpoint(pos, vel, acc, 0.0, 0.0)


class Observer(Protocol):
    """Called before each control update: may act on the simulator (wind) and returns the state to fly on."""

    def observe(self, sim: QuadrotorSim) -> ControlledState: ...


class Reference(Protocol):
    """Anything that gives a setpoint for each time since its start (s) and has a duration (s)."""

    @property
    def duration_s(self) -> float: ...

    def setpoint(self, t_s: float) -> TrajectorySetpoint: ...


@dataclass(frozen=True, slots=True)
class TrackingResult:
    """Position error over the flight (m), the physics steps flown, the crash if any, and the smallest
    distance (m) from the flown positions to a raw block (inf without a world or blocks)."""

    rms_error_m: float
    max_error_m: float
    steps: int
    crash: CrashEvent | None
    min_clearance_m: float

    @property
    def crashed(self) -> bool:
        return self.crash is not None


def track(reference: Reference, vehicle: VehicleParams, params: ParamStore, world: World | None = None,
          settle_s: float = 1.0, observer: Observer | None = None) -> TrackingResult:
    """Fly the reference from a hover at its first point and measure the (true) error at every physics step.

    Without a world the vehicle flies over an open floor at down = 0; without an observer the
    controller flies on the true state.
    """
    start = reference.setpoint(0.0)
    sim = QuadrotorSim(vehicle, world, start.pos_ned_m)
    control = FlightControl(params, vehicle)
    dt_s = PHYSICS_DT_US * 1e-6

    def flown_on() -> ControlledState:
        return sim.state if observer is None else observer.observe(sim)

    for _ in range(round(settle_s / dt_s)):
        sim.step(control.update(flown_on(), start, sim.time_us), dt_s)
    steps = round(reference.duration_s / dt_s)
    t0_us = sim.time_us
    squared, worst = 0.0, 0.0
    flown: list[Vec3] = []
    for _ in range(steps):
        sp = reference.setpoint((sim.time_us - t0_us) * 1e-6)
        sim.step(control.update(flown_on(), sp, sim.time_us), dt_s)
        pos = sim.state.pos_ned_m
        error = math.dist(pos, reference.setpoint((sim.time_us - t0_us) * 1e-6).pos_ned_m)
        squared += error * error
        worst = max(worst, error)
        flown.append(pos)
    clearance = math.inf
    if world is not None and flown:
        clearance = float(world.clearance_m(ned_to_enu(np.array(flown))).min())
    return TrackingResult(math.sqrt(squared / steps), worst, steps, sim.crash, clearance)
