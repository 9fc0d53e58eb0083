"""World: the collision model the planner and the simulator query (ENU metres, z up).

Every block is inflated per axis by the safety margin plus the vehicle's half-extents,
and the boundary is shrunk by the same amounts; the vehicle's centre is then a point.
Inflated blocks are closed and free space is open, so touching counts as a collision
(the course's zero-tolerance rule).
"""

from __future__ import annotations

import math

import numpy as np

from sim.errors import UserError
from sim.vec3 import Vec3
from sim.world import geometry
from sim.world.types import Block, WorldMap

DEFAULT_MARGIN_M = 0.5
DEFAULT_VEHICLE_HALF_EXTENTS_M: Vec3 = (0.15, 0.15, 0.25)


class World:
    """Collision queries on a WorldMap with margin_m and the vehicle box (half-extents, m) applied."""

    def __init__(
        self,
        world_map: WorldMap,
        margin_m: float = DEFAULT_MARGIN_M,
        vehicle_half_extents_m: Vec3 = DEFAULT_VEHICLE_HALF_EXTENTS_M,
    ) -> None:
        if not (math.isfinite(margin_m) and margin_m >= 0.0):
            raise UserError(f"margin {margin_m:g} m is invalid: give a finite margin >= 0 (--margin M, metres)")
        half = np.asarray(vehicle_half_extents_m, dtype=np.float64).reshape(3)
        if not (np.all(np.isfinite(half)) and np.all(half >= 0.0)):
            raise UserError(f"vehicle half-extents {tuple(half)} m are invalid: give three finite values >= 0")
        self.world_map = world_map
        self.margin_m = float(margin_m)
        self.vehicle_half_extents_m: Vec3 = tuple(float(h) for h in half)  # type: ignore[assignment]
        self.inflation_m = half + self.margin_m
        """(3,) how far each block grows and the boundary shrinks, per axis."""
        self.inflated_min_m = world_map.blocks_min_m - self.inflation_m
        """(N, 3) inflated block minima; row i belongs to world_map.blocks[i]."""
        self.inflated_max_m = world_map.blocks_max_m + self.inflation_m
        self.free_min_m = world_map.boundary.min_m + self.inflation_m
        """(3,) the shrunk boundary: free points lie strictly between free_min_m and free_max_m."""
        self.free_max_m = world_map.boundary.max_m - self.inflation_m
        self._free_bounds = (tuple(self.free_min_m.tolist()), tuple(self.free_max_m.tolist()))
        if np.any(self.free_min_m >= self.free_max_m):
            raise UserError(
                f"{world_map.name}: the boundary {world_map.boundary.describe()} shrunk by the margin "
                f"{self.margin_m:g} m plus the vehicle half-extents leaves no free space; lower --margin"
            )

    @property
    def blocks(self) -> tuple[Block, ...]:
        return self.world_map.blocks

    def inside_free_boundary(self, points_m: np.ndarray) -> np.ndarray:
        """(N,) bool: strictly inside the shrunk boundary (obstacles ignored)."""
        points_m = _as_points(points_m)
        return np.all((points_m > self.free_min_m) & (points_m < self.free_max_m), axis=1)

    def points_free(self, points_m: np.ndarray) -> np.ndarray:
        """(N,) bool for (N, 3) points: inside the shrunk boundary and in no inflated block."""
        points_m = _as_points(points_m)
        free = self.inside_free_boundary(points_m)
        free[free] = ~geometry.points_in_any_box(points_m[free], self.inflated_min_m, self.inflated_max_m)
        return free

    def point_free(self, point_m) -> bool:
        """`points_free` for one (3,) point, without the batch's overhead."""
        point = np.asarray(point_m, dtype=np.float64).reshape(3)
        if not self._inside_free_boundary_one(point):
            return False
        return not geometry.point_in_any_box(point, self.inflated_min_m, self.inflated_max_m)

    def segments_free_from(self, origin_m, ends_m: np.ndarray) -> np.ndarray:
        """(N,) bool for segments origin->ends[i] sharing one (3,) origin: `segments_free`, faster for a fan."""
        origin = np.asarray(origin_m, dtype=np.float64).reshape(3)
        ends = _as_points(ends_m)
        if not self._inside_free_boundary_one(origin):
            return np.zeros(len(ends), dtype=bool)
        if len(ends) and self._inside_free_boundary_box(ends.min(axis=0), ends.max(axis=0)):
            return ~geometry.fan_hits_any_box(origin, ends, self.inflated_min_m, self.inflated_max_m)
        free = self.inside_free_boundary(ends)
        free[free] = ~geometry.fan_hits_any_box(origin, ends[free], self.inflated_min_m, self.inflated_max_m)
        return free

    def segment_free(self, a_m, b_m) -> bool:
        """True when the whole closed segment a->b (each (3,)) is in free space."""
        a = np.asarray(a_m, dtype=np.float64).reshape(3)
        b = np.asarray(b_m, dtype=np.float64).reshape(3)
        if not (self._inside_free_boundary_one(a) and self._inside_free_boundary_one(b)):
            return False
        return not geometry.segment_hits_any_box(a, b, self.inflated_min_m, self.inflated_max_m)

    def _inside_free_boundary_one(self, point_m: np.ndarray) -> bool:
        # Plain floats: six comparisons cost less than one numpy call on a (3,) vector.
        x, y, z = point_m.tolist()
        (x0, y0, z0), (x1, y1, z1) = self._free_bounds
        return x0 < x < x1 and y0 < y < y1 and z0 < z < z1

    def _inside_free_boundary_box(self, lo_m: np.ndarray, hi_m: np.ndarray) -> bool:
        # A fan's bounding box strictly inside: every end is, without a comparison per end.
        return self._inside_free_boundary_one(lo_m) and self._inside_free_boundary_one(hi_m)

    def segments_free(self, a_m: np.ndarray, b_m: np.ndarray) -> np.ndarray:
        """(N,) bool for segments a[i]->b[i] ((N, 3) each): exact, against every inflated block.

        The shrunk boundary is convex, so both endpoints strictly inside keeps the segment inside.
        """
        a_m, b_m = _as_points(a_m), _as_points(b_m)
        if a_m.shape != b_m.shape:
            raise ValueError(f"segment endpoints differ in shape: {a_m.shape} and {b_m.shape}")
        free = self.inside_free_boundary(a_m) & self.inside_free_boundary(b_m)
        free[free] = ~geometry.segments_hit_any_box(a_m[free], b_m[free], self.inflated_min_m, self.inflated_max_m)
        return free

    def clearance_m(self, points_m: np.ndarray) -> np.ndarray:
        """(N,) Euclidean distance, m, from each point to the nearest raw block (0 inside, inf if none)."""
        points_m = _as_points(points_m)
        return geometry.nearest_box_distance(points_m, self.world_map.blocks_min_m, self.world_map.blocks_max_m)[1]

    def boundary_distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """(N,) distance, m, to the nearest raw boundary wall: positive inside, 0 on it, negative outside."""
        points_m = _as_points(points_m)
        boundary = self.world_map.boundary
        return np.minimum(points_m - boundary.min_m, boundary.max_m - points_m).min(axis=1)

    def nearest_block(self, point_m) -> tuple[Block, float] | None:
        """(the nearest raw block, its distance in m) to a (3,) point; None when the map has no blocks."""
        point = _as_points(np.reshape(point_m, (1, 3)))
        index, distance = geometry.nearest_box_distance(point, self.world_map.blocks_min_m, self.world_map.blocks_max_m)
        if index[0] < 0:
            return None
        return self.world_map.blocks[int(index[0])], float(distance[0])

    def free_volume_fraction(self, rng: np.random.Generator, samples: int) -> float:
        """Monte Carlo estimate of the fraction of the raw boundary's volume where the vehicle centre is free."""
        boundary = self.world_map.boundary
        points = rng.uniform(boundary.min_m, boundary.max_m, size=(samples, 3))
        return float(self.points_free(points).mean())

    def sample_free(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, 3) points drawn uniformly from free space by vectorised rejection sampling.

        Raises UserError when free space is too small to hit (about 1e-4 of the shrunk boundary or less).
        """
        if n < 0:
            raise ValueError(f"sample count must be >= 0, got {n}")
        kept = [np.empty((0, 3))]
        have = drawn = 0
        budget = max(1 << 20, 10_000 * n)
        while have < n:
            if drawn >= budget:
                raise UserError(
                    f"{self.world_map.name}: free space is too small to sample with margin {self.margin_m:g} m; "
                    "lower --margin"
                )
            acceptance = max(have / drawn, 1e-4) if drawn else 0.5
            batch = int(min(1 << 16, max(64, 1.2 * (n - have) / acceptance)))
            candidates = rng.uniform(self.free_min_m, self.free_max_m, size=(batch, 3))
            accepted = candidates[self.points_free(candidates)]
            kept.append(accepted)
            have += len(accepted)
            drawn += batch
        return np.concatenate(kept)[:n]


def _as_points(points_m) -> np.ndarray:
    points = np.asarray(points_m, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"expected an (N, 3) array of points, got shape {points.shape}")
    return points
