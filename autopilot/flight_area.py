"""The space a position target may lie in: the world's free boundary, in local NED (pure).

Every commanded position (DO_REPOSITION, goto, an orbit's circle, an offboard position setpoint)
is checked against it before anything flies there, so a target beyond a wall is refused with the
wall it would hit instead of being flown into it. The box is the map boundary shrunk by the
vehicle's half extents at the walls and the ceiling, so the vehicle's centre anywhere inside keeps
its body off them, and reaches down to the floor itself: a setpoint on the ground is where a landed
vehicle is (MAVSDK's offboard examples send (0, 0, 0) before starting), and the ground holds it.
"""

import math
from dataclasses import dataclass
from typing import Protocol

from autopilot.mission.geometry import NedBox
from autopilot.types import Vec3

_SIDES = (("south", "north"), ("west", "east"), ("ceiling", "floor"))
"""The wall beyond each end of each NED axis (low end first)."""


class TargetArea(Protocol):
    """Where a commanded position may lie: the FlightArea, or the geofence that contains it."""

    def point_problem(self, pos_ned_m: Vec3) -> str | None: ...

    def circle_problem(self, centre_ned_m: Vec3, radius_m: float) -> str | None: ...


@dataclass(frozen=True, slots=True)
class FlightArea:
    box: NedBox

    def point_problem(self, pos_ned_m: Vec3) -> str | None:
        """Why the point is outside (which wall, by how much), or None. A NaN coordinate is not checked."""
        return self.circle_problem(pos_ned_m, 0.0)

    def circle_problem(self, centre_ned_m: Vec3, radius_m: float) -> str | None:
        """Why a horizontal circle of `radius_m` around the centre leaves the area, or None."""
        for axis, value in enumerate(centre_ned_m):
            if math.isnan(value):
                continue
            reach_m = radius_m if axis < 2 else 0.0
            low, high = self.box.min_ned_m[axis], self.box.max_ned_m[axis]
            if value - reach_m < low:
                return _beyond(_SIDES[axis][0], low - (value - reach_m))
            if value + reach_m > high:
                return _beyond(_SIDES[axis][1], value + reach_m - high)
        return None


def _beyond(wall: str, by_m: float) -> str:
    if wall == "ceiling":
        return f"{by_m:.1f} m above the world's ceiling"
    if wall == "floor":
        return f"{by_m:.1f} m below the ground"
    return f"{by_m:.1f} m beyond the world's {wall} edge"
