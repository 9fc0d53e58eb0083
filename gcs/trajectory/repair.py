"""Fit the spline and repair its corner cuts until it is free in the inflated world.

The waypoints form a free polyline. Where the spline leaves free space, waypoints are inserted on the
polyline segments around the cut; the denser the waypoints, the closer the interpolating spline follows
the polyline, which is free. The check is at arc-length samples spaced well below the margin.
"""

import itertools
from dataclasses import dataclass

import numpy as np

from gcs.trajectory.bspline import PathSpline, fit_spline
from sim.errors import UserError
from sim.world import World

CHECK_SPACING_M = 0.05
MAX_REPAIR_ROUNDS = 12


@dataclass(frozen=True, slots=True)
class CheckedSpline:
    """A spline whose samples every `CHECK_SPACING_M` are all free; `repair_rounds` waypoint insertions it took."""

    spline: PathSpline
    repair_rounds: int
    min_clearance_m: float  # to the raw blocks, over the checked samples


def free_spline(
    waypoints_enu_m: np.ndarray, world: World, max_spacing_m: float = 0.0, spacing_m: float = CHECK_SPACING_M
) -> CheckedSpline:
    """The spline through the free polyline `waypoints_enu_m`, repaired until free; UserError if it cannot be.

    With `max_spacing_m` > 0 long segments first get evenly spaced waypoints: with even knots the quintic
    follows the polyline closely and only rounds its corners, where uneven ones make it swing wide.
    """
    waypoints = densify(np.asarray(waypoints_enu_m, dtype=float), max_spacing_m)
    for round_index in range(MAX_REPAIR_ROUNDS + 1):
        spline = fit_spline(waypoints)
        u_m, points = spline.points_every(spacing_m)
        free = world.points_free(points)
        if free.all():
            return CheckedSpline(spline, round_index, float(world.clearance_m(points).min()))
        waypoints = insert_waypoints(waypoints, np.unique(spline.segment_of(u_m[~free])))
    worst = points[~free][0]
    raise UserError(
        f"the smoothed trajectory still cuts into an inflated obstacle near ({worst[0]:.3g}, {worst[1]:.3g}, "
        f"{worst[2]:.3g}) after {MAX_REPAIR_ROUNDS} repairs: try another --seed or a smaller --margin"
    )


def insert_waypoints(waypoints_enu_m: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Split each listed segment and its neighbours at their thirds: the spline then hugs the polyline there."""
    last = len(waypoints_enu_m) - 2
    chosen = {int(i) for i in np.clip(np.concatenate([segments - 1, segments, segments + 1]), 0, last)}
    pieces = []
    for index in range(last + 1):
        a, b = waypoints_enu_m[index], waypoints_enu_m[index + 1]
        pieces.append(a[None])
        if index in chosen:
            pieces.append(np.vstack([a + (b - a) / 3.0, a + 2.0 * (b - a) / 3.0]))
    pieces.append(waypoints_enu_m[-1][None])
    return np.vstack(pieces)


def densify(waypoints_enu_m: np.ndarray, spacing_m: float) -> np.ndarray:
    """Split every segment evenly so no two consecutive waypoints are more than `spacing_m` apart."""
    if spacing_m <= 0.0:
        return waypoints_enu_m
    pieces = [waypoints_enu_m[:1]]
    for a, b in itertools.pairwise(waypoints_enu_m):
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing_m)))
        pieces.append(a + (b - a) * (np.arange(1, count + 1) / count)[:, None])
    return np.vstack(pieces)
