"""PathReference: the one reference point every path-following navigator mode flies (pure).

A path is a chain of straight legs (`leg.py`). One set of rules, from parameters, for every mode:
- acceleration along the path: MPC_ACC_HOR; vertical speed: MPC_Z_VEL_MAX_UP / MPC_Z_VEL_MAX_DN;
- corners: a flown-through corner is passed at the speed whose direction change steps the
  velocity by MPC_ACC_HOR * CORNER_STEP_S (`corner_speed_limit`): no limit along a densely
  sampled curve, a near stop at a sharp corner;
- lag: the reference slows when the vehicle falls behind by more than MPC_XY_ERR_MAX and is
  held at twice that, so it never runs away from a vehicle that cannot keep up;
- feed-forward: a flown-through leg continues the curvature, acceleration and direction of the
  leg before it, and the acceleration feed-forward is smoothed over ACC_FF_SMOOTHING_S.
The mission (one leg per item) and the polyline modes (return, reposition) use it alike, but a
polyline is no timed plan: its legs of about a metre switch between speeding up, cruising and
braking many times a second, and that stepping acceleration as a feed-forward sets the tello's
velocity loop oscillating at cruise speed, so the polyline modes fly without it.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import ParamReader, Vec3
from sim import vec3

from .leg import Leg

ACC_FF_SMOOTHING_S = 0.1
"""Time constant of the acceleration feed-forward: cruise-and-brake legs step their acceleration,
and a stepped feed-forward kicks the velocity loop's derivative term into oscillation."""
CORNER_STEP_S = 1.0
"""A flown-through corner may step the reference velocity by what MPC_ACC_HOR gives in this time."""
ARRIVAL_RADIUS_M = 0.3
"""A polyline is finished when the reference is at its end and the vehicle this close to it."""


@dataclass(frozen=True, slots=True)
class Following:
    """The leg after the one being started, when the vehicle flies through their joint."""

    end_ned_m: Vec3
    cruise_mps: float
    end_mps: float


def corner_speed_limit(a: Vec3, b: Vec3, c: Vec3, accel_mps2: float) -> float:
    """The speed at which turning at b from the leg a->b onto b->c steps the velocity by accel_mps2 * CORNER_STEP_S.

    The direction of travel changes at once at a waypoint, so the velocity steps by
    2 v sin(angle / 2): along a planner's densely sampled curve that is about its centripetal
    acceleration times the sample spacing (no limit), at a sharp corner a near stop.
    """
    u = [q - p for p, q in zip(a, b, strict=True)]
    w = [q - p for p, q in zip(b, c, strict=True)]
    norms = math.sqrt(sum(x * x for x in u)) * math.sqrt(sum(x * x for x in w))
    if norms < 1e-12:
        return math.inf
    cos_turn = max(-1.0, min(1.0, sum(x * y for x, y in zip(u, w, strict=True)) / norms))
    step_per_mps = math.sqrt(2.0 * (1.0 - cos_turn))  # 2 sin(angle / 2)
    return accel_mps2 * CORNER_STEP_S / step_per_mps if step_per_mps > 1e-9 else math.inf


class PathReference:
    """The current leg, how the next one joins it, and the reference setpoint sampled from it."""

    def __init__(self, params: ParamReader, acceleration_feed_forward: bool = True) -> None:
        self._params = params
        self._feed_forward = acceleration_feed_forward
        self.leg: Leg | None = None
        self._scale = 1.0
        self._acc_ff: Vec3 = vec3.ZERO

    @property
    def current(self) -> Leg:
        """The leg being flown (a leg must have been started)."""
        if self.leg is None:
            raise RuntimeError("no leg started")
        return self.leg

    @property
    def accel_mps2(self) -> float:
        return self._params.get("MPC_ACC_HOR")

    def start_leg(self, start_ned_m: Vec3, end_ned_m: Vec3, cruise_mps: float, end_mps: float,
                  speed_mps: float = 0.0, next_ned_m: Vec3 | None = None, curvature_end_per_m: Vec3 = vec3.ZERO,
                  following: Following | None = None) -> Leg:
        """The leg from start to end; `next_ned_m` is where the path goes after end when it is flown through."""
        accel = self.accel_mps2
        if next_ned_m is not None:
            end_mps = min(end_mps, corner_speed_limit(start_ned_m, end_ned_m, next_ned_m, accel))
        previous = self.leg if self.leg is not None and not self.leg.stop else None
        leg = Leg(start_ned_m, end_ned_m, 0.0, end_mps, accel, previous.curvature_end_per_m if previous else vec3.ZERO,
                  curvature_end_per_m)
        leg.cruise_mps = self._vertical_cap_mps(cruise_mps, leg.dir_ned[2])
        leg.speed_mps = speed_mps
        own_mps2 = leg.nominal_accel_mps2()
        leg.ff_start_mps2 = previous.ff_end_mps2 if previous else own_mps2
        following_mps2 = self._nominal_accel_mps2(end_ned_m, following, end_mps) if following else 0.0
        leg.ff_end_mps2 = own_mps2 if leg.stop else 0.5 * (own_mps2 + following_mps2)
        leg.tangent_start = previous.tangent_end if previous else leg.dir_ned
        if not leg.stop and next_ned_m is not None:
            after = unit_to(end_ned_m, next_ned_m, leg.dir_ned)
            d = leg.dir_ned
            mean = (d[0] + after[0], d[1] + after[1], d[2] + after[2])
            leg.tangent_end = unit_to(vec3.ZERO, mean, leg.dir_ned)
        else:
            leg.tangent_end = leg.dir_ned
        self.leg = leg
        return leg

    def keep_speed(self, vel_ned_mps: Vec3) -> None:
        """Start the current leg at the speed the vehicle already has along it (a resumed path)."""
        leg = self.current
        along = sum(v * d for v, d in zip(vel_ned_mps, leg.dir_ned, strict=True))
        leg.speed_mps = min(max(along, 0.0), leg.cruise_mps)

    def lag_time_s(self, pos_ned_m: Vec3, dt_s: float) -> float:
        """How much of dt_s the reference may move on, given how far the vehicle lags behind it."""
        error_m = math.dist(self.current.sample()[0], pos_ned_m)
        self._scale = min(max(2.0 - error_m / self._params.get("MPC_XY_ERR_MAX"), 0.0), 1.0)
        return dt_s * self._scale

    def setpoint(self, dt_s: float, yaw_rad: float) -> TrajectorySetpoint:
        """The reference on the current leg, velocity scaled by the lag, acceleration feed-forward smoothed."""
        pos, vel, acc = self.current.sample()
        scale, blend = self._scale, min(dt_s / ACC_FF_SMOOTHING_S, 1.0)
        vel_sp = (vel[0] * scale, vel[1] * scale, vel[2] * scale)
        if not self._feed_forward:
            return TrajectorySetpoint(pos, vel_sp, yaw_rad=yaw_rad)
        f, target = self._acc_ff, (acc[0] * scale * scale, acc[1] * scale * scale, acc[2] * scale * scale)
        self._acc_ff = (f[0] + (target[0] - f[0]) * blend, f[1] + (target[1] - f[1]) * blend,
                        f[2] + (target[2] - f[2]) * blend)
        return TrajectorySetpoint(pos, vel_sp, self._acc_ff, yaw_rad)

    def set_cruise_speed(self, cruise_mps: float) -> None:
        leg = self.current
        leg.cruise_mps = self._vertical_cap_mps(cruise_mps, leg.dir_ned[2])

    def clear(self) -> None:
        """No path (a hold, a wait, a descent): the next leg starts from rest, without feed-forward."""
        self.leg = None
        self._acc_ff = vec3.ZERO

    def _nominal_accel_mps2(self, start_ned_m: Vec3, following: Following, speed_mps: float) -> float:
        """The nominal path acceleration of the following leg when entered at speed_mps."""
        nominal = Leg(start_ned_m, following.end_ned_m, following.cruise_mps, following.end_mps, self.accel_mps2)
        nominal.speed_mps = speed_mps
        return nominal.nominal_accel_mps2()

    def _vertical_cap_mps(self, cruise_mps: float, down_component: float) -> float:
        if down_component > 1e-6:
            return min(cruise_mps, self._params.get("MPC_Z_VEL_MAX_DN") / down_component)
        if down_component < -1e-6:
            return min(cruise_mps, self._params.get("MPC_Z_VEL_MAX_UP") / -down_component)
        return cruise_mps


class PolylinePath:
    """Flies a polyline on a PathReference: through its corners at the corner speed, stopping at its end.

    Each corner's pass speed is also what braking at MPC_ACC_HOR over the legs after it allows, so
    the reference can always slow down in time for the sharp corner or the end ahead.
    """

    def __init__(self, params: ParamReader, points_ned_m: Sequence[Vec3], cruise_mps: float) -> None:
        if not points_ned_m:
            raise ValueError("a path needs at least one point")
        self._points: list[Vec3] = [(float(p[0]), float(p[1]), float(p[2])) for p in points_ned_m]
        self._reference = PathReference(params, acceleration_feed_forward=False)
        self._cruise_mps = cruise_mps
        self._index = 0
        self._last_us: int | None = None
        self._pass_mps = self._pass_speeds()
        self._start_leg(0.0)

    @property
    def end_ned_m(self) -> Vec3:
        return self._points[-1]

    def set_cruise_speed(self, cruise_mps: float) -> None:
        """DO_CHANGE_SPEED while flying: the current leg and those after it."""
        self._cruise_mps = cruise_mps
        self._pass_mps = self._pass_speeds()
        self._reference.set_cruise_speed(cruise_mps)

    def setpoint(self, pos_ned_m: Vec3, yaw_rad: float, now_us: int) -> TrajectorySetpoint:
        dt_s = 0.0 if self._last_us is None else max(now_us - self._last_us, 0) * 1e-6
        self._last_us = now_us
        time_left_s = self._reference.lag_time_s(pos_ned_m, dt_s)
        while True:
            leg = self._reference.current
            time_left_s = leg.advance(time_left_s)
            if not leg.done or self._on_last_leg:
                break
            self._index += 1
            self._start_leg(leg.speed_mps)
            if time_left_s <= 0.0:
                break
        return self._reference.setpoint(dt_s, yaw_rad)

    def finished(self, pos_ned_m: Vec3) -> bool:
        """The reference is at the end and the vehicle within ARRIVAL_RADIUS_M of it."""
        at_end = self._on_last_leg and self._reference.current.done
        return at_end and math.dist(pos_ned_m, self._points[-1]) < ARRIVAL_RADIUS_M

    @property
    def _on_last_leg(self) -> bool:
        return self._index >= len(self._points) - 2

    def _start_leg(self, speed_mps: float) -> None:
        points, i = self._points, self._index
        start, end = points[i], points[min(i + 1, len(points) - 1)]
        after = points[i + 2] if i + 2 < len(points) else None
        self._reference.start_leg(start, end, self._cruise_mps, self._pass_mps[i], speed_mps, next_ned_m=after)

    def _pass_speeds(self) -> list[float]:
        """The speed at the end of each leg: the corner's, capped by the stops further on (0 at the end)."""
        points, accel = self._points, self._reference.accel_mps2
        legs = max(len(points) - 1, 1)
        speeds = [0.0] * legs
        for i in range(legs - 2, -1, -1):
            next_length_m = math.dist(points[i + 1], points[i + 2])
            braking_mps = math.sqrt(speeds[i + 1] ** 2 + 2.0 * accel * next_length_m)
            corner_mps = corner_speed_limit(points[i], points[i + 1], points[i + 2], accel)
            speeds[i] = min(self._cruise_mps, corner_mps, braking_mps)
        return speeds


def unit_to(start: Vec3, end: Vec3, fallback: Vec3) -> Vec3:
    """The unit vector from start towards end (fallback when they coincide)."""
    delta = (end[0] - start[0], end[1] - start[1], end[2] - start[2])
    norm = math.sqrt(sum(d * d for d in delta))
    return (delta[0] / norm, delta[1] / norm, delta[2] / norm) if norm > 1e-9 else fallback
