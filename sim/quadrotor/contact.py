"""Contact of the vehicle's collision box with the world: support surfaces and crashes.

The vehicle is an axis-aligned box (half extents from the preset) centred on its position.
It may rest on the floor (the boundary's zmin) or on the top face of a block: entering a
top face from above is a touchdown. Touching any other face of a raw block, a boundary wall
or the ceiling is a crash (closed boxes: touching counts), and so is a touchdown faster than
`MAX_TOUCHDOWN_SPEED_MPS` (the whole speed: a vehicle that meets the ground sliding sideways
strikes its propellers and tips over as surely as one that drops onto it).

The check runs at every physics step, so it never misses a contact; the box may be inside an
obstacle by at most one step of travel (2 cm at 10 m/s and 500 Hz) when the crash is
reported. To keep the per-step cost to a few comparisons, the blocks near the vehicle are
gathered with numpy into a short list of plain floats and gathered again only after the
vehicle has moved half of `NEIGHBOURHOOD_M`.

All coordinates here are NED metres (the map's ENU boxes are converted once with sim.frames).
Without a world, the floor is the plane down = 0 and there are no walls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.frames import enu_to_ned
from sim.vec3 import Vec3
from sim.world import WorldMap

MAX_TOUCHDOWN_SPEED_MPS = 3.0
"""A touchdown faster than this (m/s, in any direction) is a crash into the surface."""

NEIGHBOURHOOD_M = 1.0
"""Blocks within this distance of the box are checked each step."""

_TOP_FACE_EPS_M = 1e-6
"""Resting exactly on a top face is support, not contact with the block's sides."""

_NedBox = tuple[float, float, float, float, float, float, str]  # n0, n1, e0, e1, d_top, d_bottom, description


@dataclass(frozen=True, slots=True)
class Contact:
    """What the box touched after a step: a support surface (its NED down, m) or a crash."""

    support_down_m: float | None
    crash_what: str | None


class ContactModel:
    """Support and crash checks for one vehicle box in one world (None = open floor at down 0)."""

    def __init__(self, world_map: WorldMap | None, half_extents_m: Vec3) -> None:
        self._hn, self._he, self._hd = half_extents_m[1], half_extents_m[0], half_extents_m[2]
        self._map = world_map
        if world_map is None:
            self._floor_d = 0.0
            self._walls = None
            self._boxes = np.zeros((0, 6))
            self._labels: list[str] = []
        else:
            self._floor_d = -float(world_map.boundary.min_m[2])
            self._walls = _walls_ned(world_map)
            self._boxes, self._labels = _blocks_ned(world_map)
        self._near: list[_NedBox] = []
        self._near_centre: Vec3 | None = None

    def check(self, pos_ned_m: Vec3, speed_mps: float, prev_bottom_down_m: float) -> Contact | None:
        """The contact of the box at pos_ned_m, which was at prev_bottom_down_m a step earlier; None if free."""
        n, e, d = pos_ned_m
        hn, he, hd = self._hn, self._he, self._hd
        wall = self._wall_hit(n, e, d)
        if wall is not None:
            return Contact(None, wall)
        support_d, surface = (self._floor_d, "the floor") if d + hd >= self._floor_d else (None, "")
        for n0, n1, e0, e1, top, bottom, label in self._nearby(n, e, d):
            if n + hn < n0 or n - hn > n1 or e + he < e0 or e - he > e1:
                continue
            if d + hd <= top + _TOP_FACE_EPS_M or d - hd > bottom:
                continue
            if prev_bottom_down_m > top + _TOP_FACE_EPS_M:
                return Contact(None, label)
            if support_d is None or top < support_d:
                support_d, surface = top, f"the top of {label}"
        if support_d is None:
            return None
        if speed_mps > MAX_TOUCHDOWN_SPEED_MPS:
            return Contact(
                None, f"{surface} at {speed_mps:.1f} m/s (touchdown faster than {MAX_TOUCHDOWN_SPEED_MPS} m/s)"
            )
        return Contact(support_d, None)

    def _wall_hit(self, n: float, e: float, d: float) -> str | None:
        if self._walls is None:
            return None
        n0, n1, e0, e1, ceiling_d = self._walls
        # Walls are named in the map's own ENU coordinates: north is y, east is x.
        if n - self._hn <= n0:
            wall = f"wall y = {n0:g} m"
        elif n + self._hn >= n1:
            wall = f"wall y = {n1:g} m"
        elif e - self._he <= e0:
            wall = f"wall x = {e0:g} m"
        elif e + self._he >= e1:
            wall = f"wall x = {e1:g} m"
        elif d - self._hd <= ceiling_d:
            wall = f"ceiling z = {-ceiling_d:g} m"
        else:
            return None
        return f"the boundary {wall} of {self._map.file_name}"  # type: ignore[union-attr]

    def _nearby(self, n: float, e: float, d: float) -> list[_NedBox]:
        centre = self._near_centre
        half = 0.5 * NEIGHBOURHOOD_M
        if centre is None or abs(n - centre[0]) > half or abs(e - centre[1]) > half or abs(d - centre[2]) > half:
            self._near_centre = (n, e, d)
            self._near = self._gather(n, e, d)
        return self._near

    def _gather(self, n: float, e: float, d: float) -> list[_NedBox]:
        if not len(self._boxes):
            return []
        reach = np.array([self._hn, self._hn, self._he, self._he, self._hd, self._hd]) + NEIGHBOURHOOD_M
        b = self._boxes
        close = ((b[:, 0] - reach[0] <= n) & (b[:, 1] + reach[1] >= n) & (b[:, 2] - reach[2] <= e)
                 & (b[:, 3] + reach[3] >= e) & (b[:, 4] - reach[4] <= d) & (b[:, 5] + reach[5] >= d))
        return [(*map(float, b[i]), self._labels[i]) for i in np.flatnonzero(close)]  # type: ignore[misc]


def _walls_ned(world_map: WorldMap) -> tuple[float, float, float, float, float]:
    low_n, low_e, _ = enu_to_ned(tuple(world_map.boundary.min_m))
    high_n, high_e, ceiling_d = enu_to_ned(tuple(world_map.boundary.max_m))
    return (low_n, high_n, low_e, high_e, ceiling_d)


def _blocks_ned(world_map: WorldMap) -> tuple[np.ndarray, list[str]]:
    """(N, 6) rows n0, n1, e0, e1, d_top, d_bottom, and one 'block at file:line [box]' label per row
    (the file's name, not its path: it travels in STATUSTEXT)."""
    lows = enu_to_ned(np.asarray(world_map.blocks_min_m))
    highs = enu_to_ned(np.asarray(world_map.blocks_max_m))
    rows = np.column_stack([lows[:, 0], highs[:, 0], lows[:, 1], highs[:, 1], highs[:, 2], lows[:, 2]])
    labels = [f"the block at {world_map.file_name}:{b.line} {b.box.describe()}" for b in world_map.blocks]
    return rows.reshape(-1, 6), labels
