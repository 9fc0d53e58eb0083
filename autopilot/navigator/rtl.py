"""AUTO.RTL: brake, then back along the breadcrumb trail to above home (or climb and return direct), then LAND."""

import math

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import Event, Home, ParamReader, Vec3
from sim.mavlink import FlightMode, MavSeverity
from sim.quadrotor import QuadState

from .breadcrumbs import BreadcrumbTrail
from .mode import FollowUp, yaw_of
from .stop_then_path import StopThenPath

HOME_TOLERANCE_M = 2.0
"""The trail counts as back home where it first comes this close (horizontally) to home."""


class ReturnToLaunch:
    """`ceiling_down_m`: the highest point (smallest NED down, m) a climb-and-return may reach."""

    def __init__(self, params: ParamReader, home: Home, trail: BreadcrumbTrail, cruise_mps: float,
                 ceiling_down_m: float) -> None:
        self._params = params
        self._home = home
        self._trail = trail
        self._ceiling_down_m = ceiling_down_m
        self._flight = StopThenPath(params, cruise_mps)
        self._yaw_rad = 0.0
        self._direct = False

    def activate(self, state: QuadState, now_us: int) -> Event | None:
        self._yaw_rad = yaw_of(state)
        path = self._flight.begin(state, self._return_path, now_us)
        if self._direct:
            return Event(now_us, MavSeverity.WARNING,
                         "RTL: no usable breadcrumb trail, climbing to RTL_RETURN_ALT and returning direct")
        return Event(now_us, MavSeverity.INFO, f"RTL: returning along the flown path ({len(path)} breadcrumbs)")

    def set_cruise_speed(self, cruise_mps: float) -> None:
        self._flight.set_cruise_speed(cruise_mps)

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint:
        return self._flight.setpoint(state, self._yaw_rad, now_us)

    @property
    def finished(self) -> FollowUp | None:
        return FollowUp(FlightMode.LAND, self._flight.end_ned_m, self._yaw_rad) if self._flight.arrived else None

    def _return_path(self, start_ned_m: Vec3) -> list[Vec3]:
        """Along the trail when it leads home, else climb and return direct (`_direct` says which)."""
        path = self._up_to_home(self._trail.return_path(start_ned_m))
        self._direct = len(self._trail) == 0 or self._trail.overflowed or path is None
        if self._direct or path is None:
            return self._climb_and_return_path(start_ned_m)
        return path

    def _up_to_home(self, path: list[Vec3]) -> list[Vec3] | None:
        """The return path as far as it first comes above home, ending straight above home (None: never).

        The rest of the trail is the takeoff climb; the vehicle lands from there instead.
        """
        hn, he, _ = self._home.pos_ned_m
        for k, (n, e, d) in enumerate(path):
            if math.hypot(n - hn, e - he) <= HOME_TOLERANCE_M:
                return [*path[: k + 1], (hn, he, d)]
        return None

    def _climb_and_return_path(self, pos_ned_m: Vec3) -> list[Vec3]:
        hn, he, hd = self._home.pos_ned_m
        n, e, d = pos_ned_m
        return_d = max(self._ceiling_down_m, min(d, hd - self._params.get("RTL_RETURN_ALT")))
        return [pos_ned_m, (n, e, return_d), (hn, he, return_d)]
