"""Seeded random forests in the course map format: square trunks under box canopies (ENU metres).

Trunks are placed so that, seen from above, any two leave a gap of at least `min_gap_m`
along x or y and none comes nearer than `min_gap_m` to the boundary walls. When that gap is
wider than the vehicle box plus twice the margin (1.6 m against 1.3 m by default) the
inflated trunks are disjoint and clear of the walls, and when the canopy base is above
twice the vertical inflation (3 m against 1.5 m), the layer under the canopies is one
connected free region: every such forest is solvable between endpoints kept clear of trees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.errors import UserError
from sim.vec3 import Vec3

TRUNK_RGB = (120, 80, 40)
CANOPY_RGB = (40, 150, 60)
_JITTER = 0.2
"""Trunk and canopy sizes vary uniformly by +-20% around the given values."""
_MISSES_BEFORE_GIVING_UP = 5000
"""Consecutive rejected positions after which the forest counts as full."""


@dataclass(frozen=True, slots=True)
class ForestSpec:
    """What to generate. Sizes in metres; start/goal None means mid-height at the two short ends."""

    size_m: Vec3 = (30.0, 16.0, 7.0)
    trees: int = 30
    trunk_width_m: float = 0.4
    canopy_base_m: float = 3.0
    canopy_width_m: float = 2.4
    canopy_depth_m: float = 1.5
    min_gap_m: float = 1.6
    start_enu_m: Vec3 | None = None
    goal_enu_m: Vec3 | None = None
    endpoint_clearance_m: float = 2.0
    """No trunk or canopy comes nearer (along x or y) to the start or goal."""


@dataclass(frozen=True, slots=True)
class Tree:
    """One tree: trunk centre (x, y), trunk width, canopy width and canopy top, metres."""

    x_m: float
    y_m: float
    trunk_width_m: float
    canopy_width_m: float
    canopy_top_m: float


def default_endpoints(spec: ForestSpec) -> tuple[Vec3, Vec3]:
    """(start, goal): 2 m in from the x ends, centred in y, at half the canopy base height (>= 1.5 m)."""
    size_x, size_y, _ = spec.size_m
    height = max(1.5, 0.5 * spec.canopy_base_m)
    start = spec.start_enu_m or (2.0, 0.5 * size_y, height)
    goal = spec.goal_enu_m or (size_x - 2.0, 0.5 * size_y, height)
    return start, goal


def place_trees(spec: ForestSpec, rng: np.random.Generator) -> list[Tree]:
    """Random sequential placement with the spacing rules above; UserError if the forest does not fit."""
    _check_spec(spec)
    size_x, size_y, size_z = spec.size_m
    endpoints = np.array(default_endpoints(spec))[:, :2]
    trees: list[Tree] = []
    centres = np.empty((spec.trees, 2))
    half_trunks = np.empty(spec.trees)
    misses = 0
    while len(trees) < spec.trees and misses < _MISSES_BEFORE_GIVING_UP:
        trunk, canopy = (spec.trunk_width_m, spec.canopy_width_m) * rng.uniform(1 - _JITTER, 1 + _JITTER, 2)
        reach = max(trunk, canopy) / 2
        centre = rng.uniform((reach, reach), (size_x - reach, size_y - reach))
        count = len(trees)
        fits = (
            min(centre[0], centre[1], size_x - centre[0], size_y - centre[1]) - trunk / 2 >= spec.min_gap_m
            and np.all(np.max(np.abs(endpoints - centre), axis=1) >= reach + spec.endpoint_clearance_m)
            and np.all(
                np.max(np.abs(centres[:count] - centre), axis=1) >= half_trunks[:count] + trunk / 2 + spec.min_gap_m
            )
        )
        if not fits:
            misses += 1
            continue
        misses = 0
        top = min(size_z - 0.5, spec.canopy_base_m + spec.canopy_depth_m * rng.uniform(1 - _JITTER, 1 + _JITTER))
        centres[count], half_trunks[count] = centre, trunk / 2
        trees.append(Tree(float(centre[0]), float(centre[1]), float(trunk), float(canopy), float(top)))
    if len(trees) < spec.trees:
        raise UserError(
            f"only {len(trees)} of {spec.trees} trees fit in {size_x:g} x {size_y:g} m with a "
            f"{spec.min_gap_m:g} m gap: enlarge --size, lower --trees or --min-gap"
        )
    return trees


def forest_map_text(spec: ForestSpec, rng: np.random.Generator, header: str = "") -> str:
    """The whole map file: header comments, boundary, `# start`/`# goal`, one trunk and one canopy per tree."""
    trees = place_trees(spec, rng)
    start, goal = default_endpoints(spec)
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines.append("boundary 0 0 0 " + " ".join(_num(v) for v in spec.size_m))
    lines.append("# start " + " ".join(_num(v) for v in start))
    lines.append("# goal " + " ".join(_num(v) for v in goal))
    for tree in trees:
        lines.append(_block_line(tree, tree.trunk_width_m, 0.0, spec.canopy_base_m, TRUNK_RGB))
        lines.append(_block_line(tree, tree.canopy_width_m, spec.canopy_base_m, tree.canopy_top_m, CANOPY_RGB))
    return "\n".join(lines) + "\n"


def _block_line(tree: Tree, width_m: float, z0_m: float, z1_m: float, rgb: tuple[int, int, int]) -> str:
    half = width_m / 2
    corners = (tree.x_m - half, tree.y_m - half, z0_m, tree.x_m + half, tree.y_m + half, z1_m)
    return "block " + " ".join(_num(v) for v in corners) + " " + " ".join(str(c) for c in rgb)


def _num(value: float) -> str:
    return f"{value:.3f}".rstrip("0").rstrip(".")


def _check_spec(spec: ForestSpec) -> None:
    size_x, size_y, size_z = spec.size_m
    if min(spec.size_m) <= 0 or spec.trees < 0:
        raise UserError(f"forest size {spec.size_m} m and tree count {spec.trees} must be positive")
    if min(spec.trunk_width_m, spec.canopy_width_m, spec.canopy_depth_m, spec.min_gap_m) <= 0:
        raise UserError("trunk width, canopy width, canopy depth and gap must all be > 0")
    if not 0 < spec.canopy_base_m < size_z - 0.5:
        raise UserError(
            f"canopy base {spec.canopy_base_m:g} m must lie between 0 and the ceiling {size_z:g} m minus 0.5 m"
        )
    for point in default_endpoints(spec):
        if not all(0 < p < s for p, s in zip(point, spec.size_m, strict=True)):
            raise UserError(f"start/goal {point} lies outside the forest 0-{spec.size_m}")
