"""OMPL's split of validity checking over sim.world.World: states in one class, motions in another.

One point or one segment at a time goes through the planner's grid of nearby boxes on plain floats
(`box_grid`), batches through World's vectorised kernels; both give World's answers. Both classes count
their queries, so the planner can report how much checking it did.
"""

import numpy as np

from gcs.planner.box_grid import BoxGrid
from sim.vec3 import Vec3
from sim.world import World


class StateValidityChecker:
    """Is an ENU point (metres) in open free space of the inflated world."""

    def __init__(self, world: World, grid: BoxGrid | None = None) -> None:
        self.world = world
        self.checks = 0
        self._grid = BoxGrid(world) if grid is None else grid  # a validator of the other kind may share it

    def is_valid(self, point_enu_m: np.ndarray | Vec3) -> bool:
        self.checks += 1
        if isinstance(point_enu_m, tuple):
            return self._grid.point_free(point_enu_m)
        return self._grid.point_free(tuple(np.asarray(point_enu_m, dtype=float).tolist()))

    def are_valid(self, points_enu_m: np.ndarray) -> np.ndarray:
        """bool (N,) for points (N, 3)."""
        self.checks += len(points_enu_m)
        return self.world.points_free(points_enu_m)


class MotionValidator:
    """Is the straight segment between two ENU points free (exact slab test, endpoints included)."""

    def __init__(self, world: World, grid: BoxGrid | None = None) -> None:
        self.world = world
        self.checks = 0
        self._grid = BoxGrid(world) if grid is None else grid  # a validator of the other kind may share it

    def check_motion(self, a_enu_m: np.ndarray, b_enu_m: np.ndarray) -> bool:
        self.checks += 1
        return self._grid.segment_free(tuple(np.asarray(a_enu_m, dtype=float).tolist()),
                                       tuple(np.asarray(b_enu_m, dtype=float).tolist()))

    def free_prefix(self, points_enu_m: np.ndarray) -> int:
        """How many of the polyline's segments (points (N, 3)) are free before its first blocked one (N - 1
        when none is). Checked one at a time on the grid, stopping there: a greedy chain toward a far target
        is mostly cut short, and the segments after the cut need no check."""
        corners = [(x, y, z) for x, y, z in np.asarray(points_enu_m, dtype=float).tolist()]
        free = self._grid.segment_free
        for index in range(len(corners) - 1):
            self.checks += 1
            if not free(corners[index], corners[index + 1]):
                return index
        return len(corners) - 1

    def check_motions(self, a_enu_m: np.ndarray, b_enu_m: np.ndarray) -> np.ndarray:
        """bool (N,) for segments a[i] -> b[i], a and b (N, 3); a may be one point (3,) shared by all."""
        b_enu_m = np.asarray(b_enu_m, dtype=float)
        a_enu_m = np.asarray(a_enu_m, dtype=float)
        self.checks += len(b_enu_m)
        if len(b_enu_m) == 0:
            return np.zeros(0, dtype=bool)
        if a_enu_m.ndim == 1:
            return self.world.segments_free_from(a_enu_m, b_enu_m)
        return self.world.segments_free(a_enu_m, b_enu_m)
