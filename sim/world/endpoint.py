"""Validation of a start or goal point, shared by `map info`, the planner and the fly command.

The course's hidden maps put some endpoints on the boundary or inside the safety margin;
each case gets one line that says where the point is, what it is too close to (with the
map line of the obstacle) and what to do.
"""

from __future__ import annotations

import numpy as np

from sim.errors import UserError
from sim.world import geometry
from sim.world.types import WorldMap
from sim.world.world import World

_WALLS = ("xmin", "ymin", "zmin", "xmax", "ymax", "zmax")


def format_point(point_m) -> str:
    """'(x, y, z)' with up to 4 significant decimals, for messages."""
    return "(" + ", ".join(f"{v:.4g}" for v in np.asarray(point_m, dtype=float).reshape(3)) + ")"


def parse_point(text: str, role: str = "start") -> np.ndarray:
    """(3,) ENU metres from a command-line 'X,Y,Z'; UserError naming the option otherwise."""
    parts = text.split(",")
    try:
        values = np.array([float(p) for p in parts], dtype=np.float64)
    except ValueError:
        values = np.empty(0)
    if values.shape != (3,) or not np.all(np.isfinite(values)):
        raise UserError(f"--{role} {text!r} is not three finite numbers X,Y,Z in metres (e.g. --{role} 1.5,2,1.2)")
    return values


def resolve_endpoint(world_map: WorldMap, given: np.ndarray | None, role: str = "start") -> np.ndarray:
    """The command-line point when given, else the map's `# start` / `# goal` line (or vehicle 0's
    `# start 0` / `# goal 0`); UserError when neither."""
    if given is not None:
        return np.asarray(given, dtype=np.float64)
    from_map = world_map.vehicle_endpoint_enu_m(role, 0)
    if from_map is None:
        raise UserError(f"{world_map.name}: the map has no '# {role} X Y Z' line; give --{role} X,Y,Z")
    return from_map


def check_endpoint(world: World, point_enu_m, role: str = "start") -> None:
    """Raise UserError (one line) unless point_enu_m (3,) ENU m is free space in `world`."""
    point = np.asarray(point_enu_m, dtype=np.float64).reshape(-1)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise UserError(f"{role} {tuple(point_enu_m)} is not three finite numbers x,y,z in metres")
    where = f"{role} {format_point(point)}"
    _check_boundary(world, point, where)
    _check_blocks(world, point, where)


def _check_boundary(world: World, point: np.ndarray, where: str) -> None:
    boundary = world.world_map.boundary
    walls_m = np.concatenate([boundary.min_m, boundary.max_m])
    gaps_m = np.concatenate([point - boundary.min_m, boundary.max_m - point])
    nearest = int(np.argmin(gaps_m))
    if gaps_m[nearest] < 0.0:
        raise UserError(
            f"{where} is outside the map boundary {boundary.describe()} "
            f"(beyond {_wall(nearest, walls_m)}): move it inside"
        )
    if gaps_m[nearest] == 0.0:
        raise UserError(
            f"{where} is on the map boundary ({_wall(nearest, walls_m)}), which counts as a collision: move it inside"
        )
    if not world.inside_free_boundary(point[None, :])[0]:
        needed_m = np.tile(world.inflation_m, 2)
        worst = int(np.argmin(gaps_m - needed_m))
        raise UserError(
            f"{where} is {gaps_m[worst]:.3g} m from the boundary wall {_wall(worst, walls_m)}; "
            f"the vehicle box plus the {world.margin_m:g} m margin needs more than {needed_m[worst]:.3g} m: "
            "move it or lower --margin"
        )


def _wall(index: int, walls_m: np.ndarray) -> str:
    return f"{_WALLS[index]} = {walls_m[index]:g}"


def _check_blocks(world: World, point: np.ndarray, where: str) -> None:
    inside_inflated = np.flatnonzero(np.all((point >= world.inflated_min_m) & (point <= world.inflated_max_m), axis=1))
    if inside_inflated.size == 0:
        return
    raw = world.world_map
    nearest, distance = geometry.nearest_box_distance(
        point[None, :], raw.blocks_min_m[inside_inflated], raw.blocks_max_m[inside_inflated]
    )
    block = world.blocks[int(inside_inflated[nearest[0]])]
    clearance_m = float(distance[0])
    obstacle = f"the obstacle on {raw.name}:{block.line} {block.box.describe()}"
    if clearance_m == 0.0:
        raise UserError(f"{where} is inside {obstacle} (clearance 0 m): move it")
    raise UserError(
        f"{where} has clearance {clearance_m:.3g} m to {obstacle}, inside its {world.margin_m:g} m margin plus "
        f"the vehicle box: move it or lower --margin"
    )
