"""Where several vehicles in one world start, and where they go: one point per vehicle (pure).

The rule, for `count` vehicles and a role ("start" or "goal"):
- the points given (one per vehicle) when there are any;
- else the map's numbered lines (`# start K x y z`, K from 0; vehicle 0 may use the plain line)
  when it has any, and then every vehicle needs its own;
- else a line from the one point (the flag or the map's plain line): vehicle k at the k-th of the
  points base + j * FLEET_SPACING_M north (ENU +y), j = 0, 1, ..., that are free space for the
  vehicle's box, as PX4 SITL's multi-vehicle script spawns instance N at y = 3 N m.
Any two points closer than `separation_m` are a UserError (their boxes would touch at the start).
"""

from __future__ import annotations

import itertools

import numpy as np

from sim.errors import UserError
from sim.world.endpoint import check_endpoint, format_point, resolve_endpoint
from sim.world.world import World

FLEET_SPACING_M = 3.0
MAX_SKIPPED_POINTS = 50
"""How many occupied points along the line are passed over before the line rule gives up."""


def fleet_points(world: World, given: list[np.ndarray], count: int, role: str,
                 separation_m: float) -> list[np.ndarray]:
    """One checked point per vehicle (ENU m) by the module's rule; UserError naming the problem."""
    world_map = world.world_map
    if len(given) > 1 and len(given) != count:
        raise UserError(f"{len(given)} --{role} points for {count} vehicles: give one per vehicle, or one for a line")
    if len(given) == count or (not given and count > 1 and world_map.has_numbered(role)):
        points = list(given) if given else [_numbered(world_map, role, k) for k in range(count)]
        for point in points:
            check_endpoint(world, point, role)
    else:
        points = _line(world, resolve_endpoint(world_map, given[0] if given else None, role), count, role)
    for (i, a), (j, b) in itertools.combinations(enumerate(points), 2):
        if float(np.linalg.norm(a - b)) < separation_m:
            raise UserError(f"vehicle {i}'s and vehicle {j}'s {role} {format_point(a)} and {format_point(b)} are "
                            f"closer than {separation_m:.3g} m: their boxes would touch")
    return points


def _numbered(world_map, role: str, index: int) -> np.ndarray:
    point = world_map.vehicle_endpoint_enu_m(role, index)
    if point is None:
        raise UserError(f"{world_map.name}: the map has no '# {role} {index} X Y Z' line for vehicle {index}; "
                        f"add one, or give --{role}")
    return np.asarray(point, dtype=np.float64)


def _line(world: World, base_enu_m: np.ndarray, count: int, role: str) -> list[np.ndarray]:
    base = np.asarray(base_enu_m, dtype=np.float64)
    check_endpoint(world, base, role)  # the first point is the one the user gave: its own problem, if any
    points = [base]
    step = np.array([0.0, FLEET_SPACING_M, 0.0])
    for j in range(1, count + MAX_SKIPPED_POINTS):
        if len(points) == count:
            break
        candidate = base + j * step
        try:
            check_endpoint(world, candidate, role)
        except UserError:
            continue
        points.append(candidate)
    if len(points) < count:
        raise UserError(f"no free {role} for vehicle {len(points)} within {count + MAX_SKIPPED_POINTS - 1} points "
                        f"{FLEET_SPACING_M:g} m apart north of {format_point(base)}: give each vehicle its "
                        f"'# {role} K' line")
    return points
