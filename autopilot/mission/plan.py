"""The stored items compiled once into flyable steps: NED positions, speeds, stops and path curvature."""

import enum
import math
from dataclasses import dataclass, replace

import numpy as np

from sim import vec3
from sim.mavlink import GLOBAL_FRAMES, MavCmd, MissionItem
from sim.vec3 import ZERO, Vec3

from .geometry import MissionFrames
from .validation import SPEED_DEFAULT, SPEED_UNCHANGED

NAN = math.nan


class Kind(enum.Enum):
    TAKEOFF = enum.auto()
    WAYPOINT = enum.auto()
    LOITER = enum.auto()
    DELAY = enum.auto()
    LAND = enum.auto()
    RTL = enum.auto()
    SPEED = enum.auto()


_KINDS: dict[int, Kind] = {
    MavCmd.NAV_TAKEOFF: Kind.TAKEOFF,
    MavCmd.NAV_WAYPOINT: Kind.WAYPOINT,
    MavCmd.NAV_LOITER_TIME: Kind.LOITER,
    MavCmd.NAV_DELAY: Kind.DELAY,
    MavCmd.NAV_LAND: Kind.LAND,
    MavCmd.NAV_RETURN_TO_LAUNCH: Kind.RTL,
    MavCmd.DO_CHANGE_SPEED: Kind.SPEED,
}
_FLOWN = (Kind.WAYPOINT, Kind.LOITER)


@dataclass(frozen=True, slots=True)
class PlanSettings:
    """Defaults for what an item leaves unset: MPC_XY_CRUISE (m/s) and NAV_ACC_RAD (m)."""

    cruise_mps: float
    acceptance_radius_m: float


@dataclass(frozen=True, slots=True)
class Step:
    """One item, ready to fly.

    `pos_ned_m` components are NaN where the item leaves them to the vehicle (a takeoff's
    north/east, a land's altitude, or all of them for 'here'). `speed_mps` is the speed of the
    leg that ends here (the MavCmd.DO_CHANGE_SPEED in force); `pass_mps` the speed to pass the point
    with: 0 where `stop` says the vehicle comes to rest, else the mean of the speeds of the legs
    either side chosen so that every leg, flown at a constant path acceleration, takes the time
    its length and speed give (see `_pass_speeds`), so the plan's timing is kept; the
    executive caps it at the corner's speed limit (navigator.path_reference.corner_speed_limit);
    `curvature_ned_per_m` is the path's curvature vector (1/m, towards the turn centre) at a
    flown-through waypoint, for the centripetal feed-forward, and `next_ned_m` the point the
    path turns towards there.
    """

    seq: int
    kind: Kind
    pos_ned_m: Vec3
    speed_mps: float
    hold_s: float
    radius_m: float
    yaw_rad: float
    stop: bool
    pass_mps: float = 0.0
    curvature_ned_per_m: Vec3 = ZERO
    next_ned_m: Vec3 | None = None


def compile_plan(items: tuple[MissionItem, ...], frames: MissionFrames, settings: PlanSettings) -> tuple[Step, ...]:
    """One Step per item, in seq order; the items must have passed ItemValidator."""
    speed = settings.cruise_mps
    steps = []
    for item in items:
        kind = _KINDS[item.command]
        if kind is Kind.SPEED:
            speed = _changed_speed(item, speed, settings.cruise_mps)
        radius = item.param2 if kind is Kind.WAYPOINT and item.param2 > 0 else settings.acceptance_radius_m
        hold = item.param1 if kind in (Kind.WAYPOINT, Kind.LOITER, Kind.DELAY) and item.param1 > 0 else 0.0
        yaw = math.radians(item.param4) if kind in _FLOWN and math.isfinite(item.param4) else NAN
        steps.append(Step(item.seq, kind, _position(item, kind, frames), speed, hold, radius, yaw, stop=False))
    return _with_stops_and_curvature(steps)


def _changed_speed(item: MissionItem, speed_mps: float, default_mps: float) -> float:
    if item.param1 not in (0.0, 1.0) or item.param2 == SPEED_UNCHANGED or math.isnan(item.param1):
        return speed_mps  # climb/descent speeds are not the path speed
    return default_mps if item.param2 == SPEED_DEFAULT else item.param2


def _position(item: MissionItem, kind: Kind, frames: MissionFrames) -> Vec3:
    if kind not in (Kind.TAKEOFF, Kind.WAYPOINT, Kind.LOITER, Kind.LAND):
        return (NAN, NAN, NAN)
    here = item.frame in GLOBAL_FRAMES and item.x == 0 and item.y == 0
    if kind is Kind.LAND:
        if here:
            return (NAN, NAN, NAN)
        n, e, _ = frames.position_ned_m(item.frame, item.x, item.y, 0.0)
        return (n, e, NAN)
    if kind is Kind.TAKEOFF:
        return (NAN, NAN, frames.down_m(item.frame, item.z))  # straight up from where the vehicle stands
    return frames.position_ned_m(item.frame, item.x, item.y, item.z)


def _with_stops_and_curvature(steps: list[Step]) -> tuple[Step, ...]:
    """A waypoint is flown through only when another waypoint follows it and it has no hold time."""
    nav = [i for i, step in enumerate(steps) if step.kind is not Kind.SPEED]
    out = list(steps)
    for k, i in enumerate(nav):
        step = steps[i]
        after = steps[nav[k + 1]] if k + 1 < len(nav) else None
        before = steps[nav[k - 1]] if k > 0 else None
        through = step.kind is Kind.WAYPOINT and step.hold_s == 0.0 and after is not None and after.kind in _FLOWN
        flown_to = after if through else None
        curvature = ZERO
        if flown_to is not None and before is not None and before.kind in _FLOWN:
            curvature = _curvature(before.pos_ned_m, step.pos_ned_m, flown_to.pos_ned_m)
        out[i] = replace(
            step,
            stop=flown_to is None,
            curvature_ned_per_m=curvature,
            next_ned_m=None if flown_to is None else flown_to.pos_ned_m,
        )
    return _with_pass_speeds(out, nav)


def _with_pass_speeds(steps: list[Step], nav: list[int]) -> tuple[Step, ...]:
    """Pass speeds for each run of flown-through waypoints between two stops."""
    run: list[int] = []
    for i in nav:
        if not steps[i].stop:
            run.append(i)
            continue
        if run:  # the stop that ends a run is a waypoint or loiter: flying through needs one next
            speeds = _pass_speeds([steps[j].speed_mps for j in run] + [steps[i].speed_mps])
            for j, pass_mps in zip(run, speeds, strict=True):
                steps[j] = replace(steps[j], pass_mps=pass_mps)
        run = []
    return tuple(steps)


SMOOTHING = 0.2
"""Weight of speed changes against leg timing in `_pass_speeds`."""
END_TIE = 0.5
"""Weight of the last joint's speed against the speed of the final (stopping) leg."""


def _pass_speeds(leg_speeds_mps: list[float]) -> list[float]:
    """Speeds at the n-1 joints of n legs, flown from rest; the last leg brakes to a stop on its own.

    A leg from speed a to speed b at constant acceleration takes 2 L / (a + b); it should take
    L / v for its speed v, so the joint speeds u solve, in least squares, (u[k-1] + u[k]) / 2
    = v[k] for every leg but the last (u[-1] = 0 at the start), with a SMOOTHING weight on
    u[k] - u[k-1] that damps the alternating solution and an END_TIE of the last joint to the
    last leg's speed. The normal equations are tridiagonal: one banded solve, O(n).
    """
    # Imported here: scipy.linalg is half of the autopilot's start-up (0.4 s), and only a mission needs it.
    from scipy.linalg import solve_banded

    v = np.asarray(leg_speeds_mps, dtype=float)
    n = len(v) - 1
    if n == 0:
        return []
    w2 = SMOOTHING * SMOOTHING
    inner = np.arange(n) < n - 1  # joint j also starts leg j+1, which has a timing row
    diag = 0.25 * (1 + inner) + w2 * (1 + inner)
    rhs = 0.5 * v[:-1] + 0.5 * np.where(inner, v[1:], 0.0)
    diag[-1] += END_TIE**2
    rhs[-1] += END_TIE**2 * v[-1]
    bands = np.zeros((3, n))
    bands[0, 1:] = bands[2, :-1] = 0.25 - w2
    bands[1] = diag
    u = solve_banded((1, 1), bands, rhs)
    return np.maximum(u, 0.1 * np.minimum(v[:-1], v[1:])).tolist()


def _curvature(a: Vec3, b: Vec3, c: Vec3) -> Vec3:
    """Curvature vector at b of the circle through a, b, c: towards its centre, magnitude 1/radius."""
    u, w = vec3.sub(a, b), vec3.sub(c, b)
    cross = vec3.cross(u, w)
    cross_sq = vec3.dot(cross, cross)
    if cross_sq < 1e-12:
        return ZERO
    lever = vec3.sub(vec3.scale(w, vec3.dot(u, u)), vec3.scale(u, vec3.dot(w, w)))
    centre = vec3.scale(vec3.cross(lever, cross), 1.0 / (2.0 * cross_sq))  # circumcentre relative to b
    r_sq = vec3.dot(centre, centre)
    return vec3.scale(centre, 1.0 / r_sq) if r_sq > 0 else ZERO
