"""Return along the flown path: a breadcrumb trail (like ArduPilot's SmartRTL) and a path follower.

In a cluttered world a straight line home goes through the trees, but the path the vehicle
actually flew was free. The trail keeps a point every `spacing_m` while airborne; the return
path is that trail reversed with loops cut out (two breadcrumbs closer than `spacing_m` are
joined directly, as the space between them was flown through). The same follower flies the
return, takeoff climbs and repositions: a reference point that moves along a polyline at a
speed limited by acceleration and by the distance left, never running far ahead of the vehicle.
"""

import math
from collections.abc import Sequence

import numpy as np

Vec3 = tuple[float, float, float]

_DEFAULT_SPACING_M = 1.0
_DEFAULT_CAPACITY = 4000
_MAX_LEAD_M = 2.0
_ARRIVAL_RADIUS_M = 0.3
# A turn sharper than this is flown by slowing to a stop at the corner: the cascade cannot
# reverse the velocity direction at cruise speed without losing height.
_SHARP_TURN_COS = math.cos(math.radians(30.0))


def _distance_m(a: Vec3, b: Vec3) -> float:
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


class BreadcrumbTrail:
    """Positions (NED, m) the vehicle flew through since it armed, at least `spacing_m` apart."""

    def __init__(self, spacing_m: float = _DEFAULT_SPACING_M, capacity: int = _DEFAULT_CAPACITY) -> None:
        self.spacing_m = spacing_m
        self.capacity = capacity
        self._points: list[Vec3] = []
        self.overflowed = False

    def __len__(self) -> int:
        return len(self._points)

    @property
    def points_ned_m(self) -> tuple[Vec3, ...]:
        return tuple(self._points)

    def clear(self) -> None:
        self._points.clear()
        self.overflowed = False

    def record(self, pos_ned_m: Vec3) -> None:
        """Add `pos_ned_m` if it is far enough from the last breadcrumb; cut loops when full."""
        if self._points and _distance_m(self._points[-1], pos_ned_m) < self.spacing_m:
            return
        self._points.append(pos_ned_m)
        if len(self._points) > self.capacity:
            self._points = list(_cut_loops(self._points, self.spacing_m))
            if len(self._points) > self.capacity:
                # Still full after simplification: the oldest part of the trail is lost, so the
                # return must fall back to a direct flight from where the trail then begins.
                self._points = self._points[-self.capacity :]
                self.overflowed = True

    def return_path(self, pos_ned_m: Vec3) -> list[Vec3]:
        """The way back from `pos_ned_m` to the first breadcrumb, loops cut out."""
        return _cut_loops([pos_ned_m, *reversed(self._points)], self.spacing_m)


def _cut_loops(points: Sequence[Vec3], radius_m: float) -> list[Vec3]:
    """Drop every detour: from each kept point, jump to the last later point within `radius_m`."""
    if len(points) < 3:
        return list(points)
    xyz = np.asarray(points, dtype=np.float64)
    kept = [0]
    i = 0
    last = len(points) - 1
    while i < last:
        near = np.flatnonzero(np.linalg.norm(xyz[i + 1 :] - xyz[i], axis=1) < radius_m)
        i = i + 1 + int(near[-1]) if near.size else i + 1
        kept.append(i)
    return [points[k] for k in kept]


class PathFollower:
    """A reference moving along a polyline (NED, m) for the position controller.

    The reference speed ramps up at `accel_mps2`, is capped at `cruise_mps`, slows down so it can
    stop at the end and at every sharp corner, and holds while the vehicle is more than a couple
    of metres behind it.
    """

    def __init__(self, waypoints_ned_m: Sequence[Vec3], cruise_mps: float, accel_mps2: float,
                 max_up_mps: float = math.inf, max_down_mps: float = math.inf) -> None:
        """`max_up_mps` / `max_down_mps` cap the speed on climbing and descending segments."""
        if not waypoints_ned_m:
            raise ValueError("a path needs at least one point")
        self._points = [tuple(map(float, p)) for p in waypoints_ned_m]
        self._lengths = [_distance_m(a, b) for a, b in zip(self._points, self._points[1:])]
        self.length_m = sum(self._lengths)
        self._stops_m = _sharp_corners_m(self._points, self._lengths) + [self.length_m]
        self._next_stop = 0
        self._cruise_mps = cruise_mps
        self._accel_mps2 = accel_mps2
        self._max_up_mps = max_up_mps
        self._max_down_mps = max_down_mps
        self._s_m = 0.0
        self._speed_mps = 0.0
        self._segment = 0
        self._segment_start_m = 0.0
        self._arrived = False

    @property
    def end_ned_m(self) -> Vec3:
        return self._points[-1]

    @property
    def done(self) -> bool:
        """The reference reached the end and the vehicle is within 0.3 m of it."""
        return self._arrived

    def set_cruise_speed(self, cruise_mps: float) -> None:
        self._cruise_mps = cruise_mps

    def update(self, pos_ned_m: Vec3, dt_s: float) -> tuple[Vec3, Vec3]:
        """Advance the reference by `dt_s` seconds; returns (position NED m, velocity NED m/s)."""
        ref, direction = self._point_at(self._s_m)
        if _distance_m(ref, pos_ned_m) > _MAX_LEAD_M:
            self._speed_mps = 0.0
        else:
            while self._stops_m[self._next_stop] <= self._s_m and self._next_stop < len(self._stops_m) - 1:
                self._next_stop += 1
            remaining_m = max(0.0, self._stops_m[self._next_stop] - self._s_m)
            stop_limited = math.sqrt(2.0 * self._accel_mps2 * remaining_m)
            # Never stall exactly at a corner: creep on at the speed one step of braking allows.
            stop_limited = max(stop_limited, self._accel_mps2 * dt_s)
            cap = self._vertical_cap_mps(direction[2])
            self._speed_mps = min(cap, self._speed_mps + self._accel_mps2 * dt_s, stop_limited)
            self._s_m = min(self.length_m, self._s_m + self._speed_mps * dt_s)
            ref, direction = self._point_at(self._s_m)
        at_end = self._s_m >= self.length_m
        self._arrived = at_end and _distance_m(pos_ned_m, self._points[-1]) < _ARRIVAL_RADIUS_M
        v = 0.0 if at_end else self._speed_mps
        return ref, (direction[0] * v, direction[1] * v, direction[2] * v)

    def _vertical_cap_mps(self, down_component: float) -> float:
        if down_component > 1e-6:
            return min(self._cruise_mps, self._max_down_mps / down_component)
        if down_component < -1e-6:
            return min(self._cruise_mps, self._max_up_mps / -down_component)
        return self._cruise_mps

    def _point_at(self, s_m: float) -> tuple[Vec3, Vec3]:
        # s only grows, so the current segment is a cursor: each call costs O(1) on average.
        while self._segment < len(self._lengths) and s_m > self._segment_start_m + self._lengths[self._segment]:
            self._segment_start_m += self._lengths[self._segment]
            self._segment += 1
        if self._segment >= len(self._lengths):
            return self._points[-1], (0.0, 0.0, 0.0)
        length = self._lengths[self._segment]
        a, b = self._points[self._segment], self._points[self._segment + 1]
        if length <= 0.0:
            return a, (0.0, 0.0, 0.0)
        f = (s_m - self._segment_start_m) / length
        unit = ((b[0] - a[0]) / length, (b[1] - a[1]) / length, (b[2] - a[2]) / length)
        return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])), unit


def _sharp_corners_m(points: list[Vec3], lengths: list[float]) -> list[float]:
    """Path distances (m) of the vertices where the direction turns by more than 30 degrees."""
    corners: list[float] = []
    s_m = 0.0
    for i in range(1, len(points) - 1):
        s_m += lengths[i - 1]
        a, b, c = points[i - 1], points[i], points[i + 1]
        if lengths[i - 1] <= 0.0 or lengths[i] <= 0.0:
            continue
        dot = sum((b[k] - a[k]) * (c[k] - b[k]) for k in range(3)) / (lengths[i - 1] * lengths[i])
        if dot < _SHARP_TURN_COS:
            corners.append(s_m)
    return corners
