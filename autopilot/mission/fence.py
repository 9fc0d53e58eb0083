"""The geofence and the rally points as a GCS uploads them (mission types FENCE and RALLY), stored (pure).

PX4 keeps both beside the mission: each replaced only by a whole accepted upload, downloaded as it was
uploaded, and read by the parts that use them (the geofence check, RTL's choice of a rally point) in a
typed form. treehop stores them the same way; the geofence check reads the fence, and nothing reads the rally
points yet.

    store = FenceStore()
    store.replace(items)              # raises PlanError (one line) when the items do not form a fence
    store.fence.polygons, store.fence.circles, store.fence.return_point
    rally = RallyStore(); rally.replace(items); rally.points
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.mavlink import DEG_E7, GLOBAL_FRAMES, MavCmd, MavMissionResult, MissionItem

FENCE_CAPACITY = 64
"""PX4's DM_KEY_FENCE_POINTS_MAX: the most fence items one upload may hold."""
RALLY_CAPACITY = 8
"""PX4's DM_KEY_SAFE_POINTS_MAX."""
MIN_POLYGON_VERTICES = 3

_POLYGON_COMMANDS = {MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION: True, MavCmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION: False}
_CIRCLE_COMMANDS = {MavCmd.NAV_FENCE_CIRCLE_INCLUSION: True, MavCmd.NAV_FENCE_CIRCLE_EXCLUSION: False}
FENCE_COMMANDS = frozenset(_POLYGON_COMMANDS) | frozenset(_CIRCLE_COMMANDS) | {MavCmd.NAV_FENCE_RETURN_POINT}


class PlanError(ValueError):
    """Items that each passed their check but do not form a fence together."""


@dataclass(frozen=True, slots=True)
class GeoPoint:
    """A point as a fence or rally item carries it: degrees, and metres in the item's frame."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0
    frame: int = 0

    @classmethod
    def of(cls, item: MissionItem) -> GeoPoint:
        return cls(item.x / DEG_E7, item.y / DEG_E7, item.z, item.frame)


@dataclass(frozen=True, slots=True)
class FencePolygon:
    inclusion: bool
    vertices: tuple[GeoPoint, ...]


@dataclass(frozen=True, slots=True)
class FenceCircle:
    inclusion: bool
    centre: GeoPoint
    radius_m: float


@dataclass(frozen=True, slots=True)
class Fence:
    """The uploaded geofence: inclusion/exclusion polygons and circles, and the breach return point."""

    polygons: tuple[FencePolygon, ...] = ()
    circles: tuple[FenceCircle, ...] = ()
    return_point: GeoPoint | None = None

    @classmethod
    def from_items(cls, items: tuple[MissionItem, ...]) -> Fence:
        """Consecutive vertex items of one kind with the same count (param1) make one polygon, as QGC sends them."""
        polygons: list[FencePolygon] = []
        circles: list[FenceCircle] = []
        return_point = None
        i = 0
        while i < len(items):
            item = items[i]
            if item.command in _POLYGON_COMMANDS:
                n = _vertex_count(item)
                group = items[i:i + n]
                if len(group) < n or any(v.command != item.command or _vertex_count(v) != n for v in group):
                    raise PlanError(f"Fence: item {item.seq}: polygon needs {n} vertices")
                polygons.append(FencePolygon(_POLYGON_COMMANDS[MavCmd(item.command)], tuple(map(GeoPoint.of, group))))
                i += n
                continue
            if item.command in _CIRCLE_COMMANDS:
                circles.append(FenceCircle(_CIRCLE_COMMANDS[MavCmd(item.command)], GeoPoint.of(item), item.param1))
            else:
                return_point = GeoPoint.of(item)
            i += 1
        return cls(tuple(polygons), tuple(circles), return_point)


def fence_item_problem(item: MissionItem) -> tuple[MavMissionResult, str] | None:
    """Why one FENCE item is refused at upload (the result and a STATUSTEXT), or None."""
    if item.command not in FENCE_COMMANDS:
        return MavMissionResult.UNSUPPORTED, f"Fence: item {item.seq} is command {item.command}, not a fence item"
    position = _position_problem(item, "Fence")
    if position is not None:
        return position
    if item.command in _POLYGON_COMMANDS and _vertex_count(item) < MIN_POLYGON_VERTICES:
        return MavMissionResult.ERROR, "Fence: too few vertices"  # PX4's answer and text
    if item.command in _CIRCLE_COMMANDS and not (math.isfinite(item.param1) and item.param1 > 0.0):
        return MavMissionResult.INVALID_PARAM1, f"Fence: circle radius {item.param1} m must be positive"
    return None


def rally_item_problem(item: MissionItem) -> tuple[MavMissionResult, str] | None:
    """Why one RALLY item is refused at upload, or None."""
    if item.command != MavCmd.NAV_RALLY_POINT:
        return MavMissionResult.UNSUPPORTED, f"Rally: item {item.seq} is command {item.command}, not a rally point"
    return _position_problem(item, "Rally")


class FenceStore:
    """The stored fence: the items as uploaded (for download) and their typed form."""

    def __init__(self) -> None:
        self.items: tuple[MissionItem, ...] = ()
        self.fence = Fence()

    def replace(self, items: tuple[MissionItem, ...]) -> None:
        fence = Fence.from_items(items)
        self.items, self.fence = items, fence

    def clear(self) -> None:
        self.replace(())


class RallyStore:
    """The stored rally points (safe points), as uploaded."""

    def __init__(self) -> None:
        self.items: tuple[MissionItem, ...] = ()
        self.points: tuple[GeoPoint, ...] = ()

    def replace(self, items: tuple[MissionItem, ...]) -> None:
        self.items, self.points = items, tuple(map(GeoPoint.of, items))

    def clear(self) -> None:
        self.replace(())


def _vertex_count(item: MissionItem) -> int:
    """param1 of a polygon vertex, rounded as PX4 reads it (NaN counts as none)."""
    return int(item.param1 + 0.5) if math.isfinite(item.param1) else 0


def _position_problem(item: MissionItem, what: str) -> tuple[MavMissionResult, str] | None:
    if item.frame not in GLOBAL_FRAMES:
        return MavMissionResult.UNSUPPORTED_FRAME, f"{what}: item {item.seq} needs a global frame, not {item.frame}"
    if abs(item.x) > 90 * DEG_E7:
        return MavMissionResult.INVALID_PARAM5_X, f"{what}: item {item.seq} latitude is outside [-90, 90]"
    if abs(item.y) > 180 * DEG_E7:
        return MavMissionResult.INVALID_PARAM6_Y, f"{what}: item {item.seq} longitude is outside [-180, 180]"
    return None
