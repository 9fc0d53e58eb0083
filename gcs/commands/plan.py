"""`treehop-gcs plan MAP -o DIR`: plan a flight and write the run folder's plan files and gcs.rrd.

The planning flags are shared with `fly`: `add_plan_arguments(parser)` declares them and
`plan_options_from_args(args)` / `endpoints_from_args(args, world_map)` read them back.
"""

import argparse
import dataclasses
import math
import pathlib
import uuid

import numpy as np

from gcs.planning import FlightPlan, PlanOptions, plan_flight
from sim.errors import UserError
from sim.frames import enu_to_ned
from sim.geodesy import DEFAULT_HOME, projection_placing
from sim.world import World, WorldMap, load_map, parse_point, resolve_endpoint
from sim.world.endpoint import format_point


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "plan", help="plan a collision-free trajectory and its mission (no flight)",
        description="Plan with RRT*, shortcut, smooth into a timed quintic B-spline, and write the mission and logs.",
    )
    parser.add_argument("map", type=pathlib.Path, metavar="MAP", help="map file (course format, ENU metres, z up)")
    add_plan_arguments(parser)
    place = parser.add_mutually_exclusive_group()
    place.add_argument(
        "--home", default=None, metavar="LAT,LON,ALT",
        help="geodetic point of the spot the vehicle rests on below the start, deg, deg, m AMSL, as "
             f"treehop-autopilot's --home (default PX4 SITL home {DEFAULT_HOME})",
    )
    place.add_argument("--origin", default=None, metavar="LAT,LON,ALT",
                       help="geodetic point of the map's ENU origin instead, as treehop-autopilot's --origin")
    parser.add_argument("-o", "--output", type=pathlib.Path, required=True, metavar="DIR", help="run folder to write")
    parser.set_defaults(run=run)


def add_plan_arguments(parser: argparse.ArgumentParser) -> None:
    """The planning flags `plan` and `fly` share."""
    parser.add_argument("--start", metavar="X,Y,Z", action="append", default=[],
                        help="start, ENU metres (default: the map's '# start' line); fly --vehicles: one per vehicle")
    parser.add_argument("--goal", metavar="X,Y,Z", action="append", default=[],
                        help="goal, ENU metres (default: the map's '# goal' line); fly --vehicles: one per vehicle")
    parser.add_argument(
        "--seed", type=int, default=0, help="random seed: the same seed gives the same plan (default 0)"
    )
    parser.add_argument("--vmax", type=float, default=2.0, metavar="V", help="maximum speed, m/s (default 2.0)")
    parser.add_argument(
        "--amax", type=float, default=1.0, metavar="A", help="maximum acceleration, m/s^2 (default 1.0)"
    )
    parser.add_argument(
        "--margin", type=float, default=0.5, metavar="M", help="safety margin around obstacles, m (default 0.5)"
    )
    parser.add_argument(
        "--planner",
        choices=("paper", "best"),
        default="best",
        help="'paper': the seed paper's RRT*; "
        "'best' (default): plus informed sampling, shortcutting, curvature-aware timing",
    )
    parser.add_argument("--time-budget", type=float, default=None, metavar="S",
                        help="grow the trees for S seconds, within the iteration count (default: until converged)")
    parser.add_argument("--iterations", type=int, default=None, metavar="N",
                        help="grow the trees for N iterations (default: until the path has converged, at most the "
                             "planner's adaptive count)")


def plan_options_from_args(args: argparse.Namespace) -> PlanOptions:
    """The planning options; the map's origin is PX4's home until `placed_options` places the map."""
    return PlanOptions(
        margin_m=args.margin, vmax_mps=args.vmax, amax_mps2=args.amax, planner=args.planner, seed=args.seed,
        time_budget_s=args.time_budget, max_iterations=args.iterations, home=DEFAULT_HOME,
    )


def placed_options(args: argparse.Namespace, options: PlanOptions, world_map: WorldMap,
                   start_enu_m: np.ndarray) -> PlanOptions:
    """The options with the map's origin where treehop-autopilot puts it for the same flags: the ground below
    the start at --home (default PX4's home), or the ENU origin at --origin, so the files fly unchanged."""
    if args.origin is not None:
        return dataclasses.replace(options, home=parse_triple(args.origin, "--origin", "LAT,LON,ALT"))
    home = DEFAULT_HOME if args.home is None else parse_triple(args.home, "--home", "LAT,LON,ALT")
    half_x, half_y, _ = options.vehicle_half_extents_m
    x, y, z = (float(v) for v in start_enu_m)
    ground_ned_m = enu_to_ned((x, y, world_map.support_height_m(x, y, z, half_x, half_y)))
    try:
        projection = projection_placing(ground_ned_m, home)
    except ValueError as exc:
        raise UserError(f"--home {','.join(f'{v:g}' for v in home)}: {exc}") from None
    return dataclasses.replace(options, home=(projection.ref_lat_deg, projection.ref_lon_deg, projection.ref_alt_m))


def endpoints_from_args(args: argparse.Namespace, world_map: WorldMap) -> tuple[np.ndarray, np.ndarray]:
    """--start/--goal, else the map's own `# start` / `# goal`; UserError when neither gives one."""
    start, goal = (resolve_endpoint(world_map, parse_point(single_point(texts, role), role) if texts else None, role)
                   for role, texts in (("start", args.start), ("goal", args.goal)))
    return start, goal


def single_point(texts: list[str], role: str) -> str:
    """The one --start/--goal text of a one-vehicle command; UserError for several."""
    if len(texts) > 1:
        raise UserError(f"--{role} given {len(texts)} times: one vehicle has one {role} (several are for "
                        "fly --vehicles N)")
    return texts[0]


def parse_triple(text: str, flag: str, form: str = "X,Y,Z") -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = tuple(float(part) for part in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise UserError(f"{flag} {text!r} is not three numbers {form}, e.g. {flag} 1.5,2,3")
    return values  # type: ignore[return-value]


def run(args: argparse.Namespace) -> int:
    import rerun as rr  # here, not at import: `treehop-gcs --help` should not pay for rerun

    from gcs.rerun_plan import log_plan
    from gcs.run_folder import write_plan_files

    world_map = load_map(args.map)
    start, goal = endpoints_from_args(args, world_map)
    options = placed_options(args, plan_options_from_args(args), world_map, start)
    plan = plan_flight(world_map, start, goal, options)
    write_plan_files(plan, args.output)
    rec = rr.RecordingStream("treehop", recording_id=str(uuid.uuid4()))
    rec.save(args.output / "gcs.rrd")
    log_plan(rec, world_map, World(world_map, options.margin_m, options.vehicle_half_extents_m), plan)
    rec.disconnect()
    print(summary(plan, world_map, args.output))
    return 0


def summary(plan: FlightPlan, world_map: WorldMap, run_dir: pathlib.Path) -> str:
    stats = plan.stats
    first = "none" if stats.time_to_first_solution_s is None else f"{stats.time_to_first_solution_s:.3f} s"
    return "\n".join(
        [
            f"planner {plan.config.describe()}",
            f"{world_map.name}: {format_point(plan.start_enu_m)} -> {format_point(plan.goal_enu_m)}, "
            f"seed {stats.seed}, margin {stats.margin_m:g} m",
            f"RRT*: {stats.iterations} iterations, {stats.nodes} nodes, first solution {first}, "
            f"planning {stats.planning_time_s:.2f} s",
            f"path: raw {stats.raw_length_m:.2f} m, short {stats.short_length_m:.2f} m "
            f"({len(plan.short_path_enu_m)} waypoints), "
            f"trajectory {stats.trajectory_length_m:.2f} m in {stats.duration_s:.1f} s",
            f"limits: max speed {stats.max_speed_mps:.2f} m/s, "
            f"max acceleration {stats.max_acceleration_mps2:.2f} m/s^2, "
            f"min clearance {stats.min_clearance_m:.2f} m",
            f"mission: {stats.mission_items} items; files in {run_dir}",
        ]
    )
