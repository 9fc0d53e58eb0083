"""The ground station's planning entry point: map + start + goal + options -> FlightPlan.

    from gcs.planning import PlanOptions, FlightPlan, plan_flight
    plan = plan_flight(world_map, start_enu_m, goal_enu_m, PlanOptions(seed=0))

RRT* in the inflated world (plus a 2 cm buffer), shortcutting and pulling the path taut,
the quintic B-spline repaired until free in the inflated world, trapezoidal timing with uniform time
scaling, then the mission. Every failure a user can cause raises UserError with one line.
"""

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gcs.mission.encode import DEFAULT_WAYPOINT_SPACING_S, MissionGeometry, encode_mission
from gcs.planner.box_grid import BoxGrid
from gcs.planner.config import PlannerConfig, PlannerName
from gcs.planner.rrt_star import CostSample, RrtStar, RrtStarResult, path_length_m
from gcs.planner.simplify import reduce_vertices, shortcut, tighten
from gcs.planner.tree import Tree
from gcs.planner.validity import MotionValidator, StateValidityChecker
from gcs.trajectory.repair import densify, free_spline
from gcs.trajectory.sampling import time_trajectory
from gcs.trajectory.types import Trajectory
from sim.errors import UserError
from sim.geodesy import DEFAULT_HOME, LocalProjection
from sim.mavlink import MissionItem
from sim.world import DEFAULT_VEHICLE_HALF_EXTENTS_M, World, WorldMap, check_endpoint

PLANNING_BUFFER_M = 0.02  # extra clearance the planner keeps beyond the margin (see _nested_worlds)


@dataclass(frozen=True, slots=True)
class PlanOptions:
    """What the user chooses. Metres, m/s, m/s^2, seconds; `home` is the geodetic point (lat deg, lon deg,
    alt m AMSL) at the map's ENU origin. `max_iterations` overrides the planner's adaptive count."""

    margin_m: float = 0.5
    vmax_mps: float = 2.0
    amax_mps2: float = 1.0
    planner: PlannerName = "best"
    seed: int = 0
    time_budget_s: float | None = None
    home: tuple[float, float, float] = DEFAULT_HOME
    max_iterations: int | None = None
    vehicle_half_extents_m: tuple[float, float, float] = DEFAULT_VEHICLE_HALF_EXTENTS_M
    waypoint_spacing_s: float = DEFAULT_WAYPOINT_SPACING_S


@dataclass(frozen=True, slots=True)
class PlanStats:
    """The numbers plan.json records (metres, seconds, m/s, m/s^2)."""

    planner: dict[str, object]
    seed: int
    margin_m: float
    vmax_mps: float
    amax_mps2: float
    iterations: int
    nodes: int
    state_checks: int
    motion_checks: int
    time_to_first_solution_s: float | None
    planning_time_s: float
    total_time_s: float
    raw_length_m: float
    short_length_m: float
    trajectory_length_m: float
    duration_s: float
    max_speed_mps: float
    max_acceleration_mps2: float
    min_clearance_m: float
    repair_rounds: int
    mission_items: int
    start_enu_m: list[float]
    goal_enu_m: list[float]
    home_enu_m: list[float]
    origin: list[float]

    def as_dict(self) -> dict[str, object]:
        return dataclasses.asdict(self)


@dataclass(frozen=True, slots=True)
class FlightPlan:
    """Everything planned for one flight. ENU metres; `home_enu_m` is where the vehicle spawns
    (landed below the start)."""

    start_enu_m: np.ndarray
    goal_enu_m: np.ndarray
    home_enu_m: np.ndarray
    config: PlannerConfig
    options: PlanOptions
    raw_path_enu_m: np.ndarray
    short_path_enu_m: np.ndarray
    spline_waypoints_enu_m: np.ndarray
    trees: tuple[Tree, ...]  # from the start, then (bidirectional) from the goal
    cost_history: tuple[CostSample, ...]
    trajectory: Trajectory
    mission_items: list[MissionItem]
    stats: PlanStats


def plan_flight(
    world_map: WorldMap,
    start_enu_m,
    goal_enu_m,
    options: PlanOptions = PlanOptions(),
    clock: Callable[[], float] = time.perf_counter,
) -> FlightPlan:
    """Plan a checked, timed, collision-free flight from start to goal; UserError on bad input or no path."""
    began_s = clock()
    _check_options(options)
    world = World(world_map, options.margin_m, options.vehicle_half_extents_m)
    start, goal = _endpoints(world, start_enu_m, goal_enu_m)
    config = planner_config(options, float(np.linalg.norm(goal - start)))
    planning_world, check_world = _nested_worlds(world, start, goal)
    rng = np.random.default_rng(options.seed)
    grid = BoxGrid(planning_world)
    motion = MotionValidator(planning_world, grid)
    bounds = (planning_world.free_min_m, planning_world.free_max_m)
    result = _solve(config, StateValidityChecker(planning_world, grid), motion, bounds, clock, start, goal, rng)
    raw_path = _solved_path(result, config)
    short_path = simplify_path(raw_path, config, motion, rng)
    checked = free_spline(short_path, check_world, config.spline_spacing_m)
    trajectory = time_trajectory(checked.spline, options.vmax_mps, options.amax_mps2, config.curvature_speed_limit)
    # Home and the landing point are where the vehicle's centre rests: on the support surface, half its height up.
    half_x, half_y, half_z = options.vehicle_half_extents_m
    home = np.array([start[0], start[1], _rest_height_m(world_map, start, half_x, half_y) + half_z])
    land = np.array([goal[0], goal[1], _rest_height_m(world_map, goal, half_x, half_y) + half_z])
    geometry = MissionGeometry(LocalProjection(*options.home), home, land)
    items = encode_mission(trajectory, world, geometry, options.waypoint_spacing_s)
    stats = PlanStats(
        planner=config.as_dict(),
        seed=options.seed,
        margin_m=options.margin_m,
        vmax_mps=options.vmax_mps,
        amax_mps2=options.amax_mps2,
        iterations=result.iterations,
        nodes=sum(tree.size for tree in result.trees),
        state_checks=result.state_checks,
        motion_checks=result.motion_checks,
        time_to_first_solution_s=result.first_solution_time_s,
        planning_time_s=result.planning_time_s,
        total_time_s=clock() - began_s,
        raw_length_m=path_length_m(raw_path),
        short_length_m=path_length_m(short_path),
        trajectory_length_m=trajectory.length_m,
        duration_s=trajectory.duration_s,
        max_speed_mps=trajectory.max_speed_mps,
        max_acceleration_mps2=trajectory.max_acceleration_mps2,
        min_clearance_m=checked.min_clearance_m,
        repair_rounds=checked.repair_rounds,
        mission_items=len(items),
        start_enu_m=start.tolist(),
        goal_enu_m=goal.tolist(),
        home_enu_m=home.tolist(),
        origin=list(options.home),
    )
    return FlightPlan(
        start_enu_m=start, goal_enu_m=goal, home_enu_m=home, config=config, options=options, raw_path_enu_m=raw_path,
        short_path_enu_m=short_path, spline_waypoints_enu_m=checked.spline.waypoints_enu_m, trees=result.trees,
        cost_history=result.cost_history, trajectory=trajectory, mission_items=items, stats=stats,
    )


def planner_config(options: PlanOptions, distance_m: float) -> PlannerConfig:
    """The named planner's adaptive config for this start-goal distance, with the options' overrides.

    An iteration count or a time budget the user gives is run out: it replaces the convergence stop."""
    config = PlannerConfig.named(options.planner, distance_m)
    run_out = options.max_iterations is not None or options.time_budget_s is not None
    return dataclasses.replace(
        config,
        time_budget_s=options.time_budget_s,
        max_iterations=config.max_iterations if options.max_iterations is None else options.max_iterations,
        converge_iterations=0 if run_out else config.converge_iterations,
    )


def simplify_path(
    raw_path: np.ndarray, config: PlannerConfig, motion: MotionValidator, rng: np.random.Generator
) -> np.ndarray:
    """The config's simplification: vertex reduction, random shortcuts, pulling taut, reduction again
    (each optional)."""
    path = reduce_vertices(raw_path, motion) if config.reduce_vertices else raw_path
    path = shortcut(path, motion, rng, config.shortcut_iterations, config.shortcut_continuous)
    if config.tighten_rounds:
        path = tighten(densify(path, config.tighten_spacing_m), motion, config.tighten_rounds, halvings=10)
    return reduce_vertices(path, motion) if config.reduce_vertices else path


def _rest_height_m(world_map: WorldMap, point_enu_m: np.ndarray, half_x_m: float, half_y_m: float) -> float:
    """The height of the surface the vehicle's footprint rests on below the point."""
    return world_map.support_height_m(
        float(point_enu_m[0]), float(point_enu_m[1]), float(point_enu_m[2]), half_x_m, half_y_m
    )


def _check_options(options: PlanOptions) -> None:
    for name, value in (("vmax", options.vmax_mps), ("amax", options.amax_mps2)):
        if not (math.isfinite(value) and value > 0.0):
            raise UserError(f"--{name} {value} must be a positive number")
    if options.time_budget_s is not None and not (math.isfinite(options.time_budget_s) and options.time_budget_s > 0.0):
        raise UserError(f"--time-budget {options.time_budget_s} must be a positive number of seconds")
    if options.max_iterations is not None and options.max_iterations < 1:
        raise UserError(f"--iterations {options.max_iterations} must be at least 1")


def _endpoints(world: World, start_enu_m, goal_enu_m) -> tuple[np.ndarray, np.ndarray]:
    check_endpoint(world, start_enu_m, "start")
    check_endpoint(world, goal_enu_m, "goal")
    start, goal = np.asarray(start_enu_m, dtype=float), np.asarray(goal_enu_m, dtype=float)
    if np.array_equal(start, goal):
        raise UserError(f"start and goal are the same point {tuple(start.tolist())}: give a different --goal")
    return start, goal


def _nested_worlds(world: World, start: np.ndarray, goal: np.ndarray) -> tuple[World, World]:
    """(planning world, spline-check world): the margin plus PLANNING_BUFFER_M and plus half of it.

    The planner's paths keep that hair of clearance, so the spline that converges to them under repair
    can be held to half of it, and the chords between its samples (mission legs) stay free in `world`.
    Without the buffer when start or goal lies inside it.
    """
    planning, check = (
        World(world.world_map, world.margin_m + extra_m, world.vehicle_half_extents_m)
        for extra_m in (PLANNING_BUFFER_M, 0.5 * PLANNING_BUFFER_M)
    )
    if not planning.points_free(np.vstack([start, goal])).all():
        return world, world
    return planning, check


def _solve(config: PlannerConfig, checker: StateValidityChecker, motion: MotionValidator,
           bounds: tuple[np.ndarray, np.ndarray], clock: Callable[[], float], start: np.ndarray, goal: np.ndarray,
           rng: np.random.Generator) -> RrtStarResult:
    """RRT*; without a solution (and without a time budget), fresh trees with twice the iterations, as
    `config.regrow_unsolved` allows. The generator's stream continues, so a seed still fixes the result."""
    result = RrtStar(config, checker, motion, bounds, clock).solve(start, goal, rng)
    for _ in range(config.regrow_unsolved if config.time_budget_s is None else 0):
        if result.path_enu_m is not None:
            break
        config = dataclasses.replace(config, max_iterations=2 * config.max_iterations)
        result = RrtStar(config, checker, motion, bounds, clock).solve(start, goal, rng)
    return result


def _solved_path(result: RrtStarResult, config: PlannerConfig) -> np.ndarray:
    if result.path_enu_m is not None:
        return result.path_enu_m
    budget = (
        f"{result.planning_time_s:.3g} s" if config.time_budget_s is not None else f"{result.iterations} iterations"
    )
    reach = (
        "the trees from start and goal came no closer than" if config.bidirectional else "the tree came no closer than"
    )
    apart = "to each other" if config.bidirectional else "to the goal"
    raise UserError(
        f"no path from start to goal within {budget}: {reach} {result.closest_approach_m:.3g} m {apart}; "
        f"raise --time-budget, try another --seed or lower --margin"
    )
