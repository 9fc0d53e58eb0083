"""`treehop-gcs map info`: what a map holds and whether its start and goal are flyable."""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from sim.world import (
    DEFAULT_MARGIN_M,
    World,
    check_endpoint,
    format_point,
    load_map,
    parse_point,
    resolve_endpoint,
)

FREE_FRACTION_SAMPLES = 100_000
FREE_FRACTION_SEED = 0


def register(subparsers: argparse._SubParsersAction) -> None:
    map_parser = subparsers.add_parser("map", help="inspect map files", description="Inspect map files.")
    actions = map_parser.add_subparsers(dest="map_action", required=True, metavar="ACTION")
    info = actions.add_parser(
        "info",
        help="summarise a map and check its start and goal",
        description="Boundary, obstacles, free volume, and the clearance of start and goal. Exit status 2 "
        "when the map is broken or the start or goal is not free with the given margin.",
    )
    info.add_argument("map", type=pathlib.Path, help="map file (course format)")
    info.add_argument("--start", metavar="X,Y,Z", help="start point, ENU metres (overrides the map's '# start')")
    info.add_argument("--goal", metavar="X,Y,Z", help="goal point, ENU metres (overrides the map's '# goal')")
    info.add_argument(
        "--margin", type=float, default=DEFAULT_MARGIN_M, metavar="M",
        help=f"safety margin around every obstacle, metres (default {DEFAULT_MARGIN_M})",
    )
    info.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    world_map = load_map(args.map)
    world = World(world_map, margin_m=args.margin)
    given = {
        role: parse_point(text, role) if text else None for role, text in (("start", args.start), ("goal", args.goal))
    }
    for line in describe_world(world):
        print(line)
    endpoints = {}
    for role in ("start", "goal"):
        if given[role] is None and world_map.endpoint_enu_m(role) is None:
            print(f"{role:<10} none (add a '# {role} X Y Z' line or give --{role} X,Y,Z)")
            continue
        point = resolve_endpoint(world_map, given[role], role)
        print(describe_endpoint(world, point, role))
        endpoints[role] = point
    if len(endpoints) == 2:
        print(f"{'distance':<10} {np.linalg.norm(endpoints['goal'] - endpoints['start']):.2f} m from start to goal")
    for role, point in endpoints.items():
        check_endpoint(world, point, role)
    return 0


def describe_world(world: World) -> list[str]:
    """The map's summary lines: boundary, obstacles, margin and vehicle box, free-volume fraction."""
    boundary = world.world_map.boundary
    size = " x ".join(f"{v:g}" for v in boundary.size_m)
    box = " x ".join(f"{2 * h:g}" for h in world.vehicle_half_extents_m)
    inflation = ", ".join(f"{v:g}" for v in world.inflation_m)
    fraction = world.free_volume_fraction(np.random.default_rng(FREE_FRACTION_SEED), FREE_FRACTION_SAMPLES)
    return [
        f"{'map':<10} {world.world_map.name}",
        f"{'boundary':<10} {boundary.describe()} ({size} m)",
        f"{'obstacles':<10} {len(world.blocks)} blocks",
        f"{'margin':<10} {world.margin_m:g} m; vehicle box {box} m; obstacles grow by ({inflation}) m",
        f"{'free':<10} {100 * fraction:.1f}% of the boundary volume is free for the vehicle centre "
        f"(Monte Carlo, {FREE_FRACTION_SAMPLES} samples, seed {FREE_FRACTION_SEED})",
    ]


def describe_endpoint(world: World, point_enu_m: np.ndarray, role: str) -> str:
    """One line: the point, its clearance to the nearest raw block (with its map line) and to the walls."""
    nearest = world.nearest_block(point_enu_m)
    wall_m = world.boundary_distance_m(point_enu_m[None, :])[0]
    if nearest is None:
        obstacle = "no obstacles"
    else:
        block, distance_m = nearest
        obstacle = f"clearance {distance_m:.2f} m (obstacle on line {block.line})"
    return f"{role:<10} {format_point(point_enu_m)}  {obstacle}, {wall_m:.2f} m from the boundary"
