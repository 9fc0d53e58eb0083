"""The breadcrumb trail AUTO.RTL returns along (like ArduPilot's SmartRTL).

In a cluttered world a straight line home goes through the trees, but the path the vehicle
actually flew was free. The trail keeps a point every `spacing_m` while airborne; the return
path is that trail reversed with loops cut out (two breadcrumbs closer than `spacing_m` are
joined directly, as the space between them was flown through).
"""

import math
from collections.abc import Sequence

import numpy as np

from autopilot.types import Vec3

_DEFAULT_SPACING_M = 1.0
_DEFAULT_CAPACITY = 4000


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
