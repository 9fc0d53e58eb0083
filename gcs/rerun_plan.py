"""Logging a FlightPlan to a Rerun RecordingStream: the map, the tree as it grew, the paths, the trajectory.

Static entities under `world/` (ENU, z up). The tree `world/plan/tree` is on two timelines: its growth
on the `plan_iter` sequence timeline, as snapshots of all edges (so a rewire shows as an edge moving),
and the finished tree at `sim_time` 0, so the flight's own timeline shows it from its first instant.
The best cost is on `plan_iter`. Obstacles are translucent so the paths and the flown trail show
through the canopies; the inflated boxes (what the planner avoids) are faint wireframes.
"""

import numpy as np
import rerun as rr

from gcs.planner.tree import Tree
from gcs.planning import FlightPlan
from sim.world import World, WorldMap

TREE_SNAPSHOTS = 40
_ARROW_SPACING_S = 0.5
_PATH_COLOUR = (255, 200, 0)
_SHORT_COLOUR = (0, 200, 255)
_TRAJECTORY_COLOUR = (255, 255, 255)
_TREE_COLOUR = (140, 140, 140, 70)
_OBSTACLE_ALPHA = 90
_INFLATED_RGBA = (255, 255, 255, 40)


def log_plan(rec: rr.RecordingStream, world_map: WorldMap, world: World, plan: FlightPlan) -> None:
    """Log the map, the tree growth, the raw and short paths and the trajectory with velocity arrows."""
    log_map(rec, world_map, world)
    _log_tree_growth(rec, plan)
    _log_cost(rec, plan)
    trajectory = plan.trajectory
    every = max(1, round(_ARROW_SPACING_S / float(trajectory.t_s[1] - trajectory.t_s[0])))
    for path, archetype in (
        ("world/plan/start", rr.Points3D([plan.start_enu_m], radii=0.15, colors=[(0, 255, 0)])),
        ("world/plan/goal", rr.Points3D([plan.goal_enu_m], radii=0.15, colors=[(255, 0, 0)])),
        ("world/plan/path_raw", rr.LineStrips3D([plan.raw_path_enu_m], radii=0.03, colors=[_PATH_COLOUR])),
        ("world/plan/path_short", rr.LineStrips3D([plan.short_path_enu_m], radii=0.04, colors=[_SHORT_COLOUR])),
        ("world/plan/spline_waypoints", rr.Points3D(plan.spline_waypoints_enu_m, radii=0.05, colors=[_SHORT_COLOUR])),
        ("world/plan/trajectory", rr.LineStrips3D([trajectory.pos_enu_m], radii=0.03, colors=[_TRAJECTORY_COLOUR])),
        ("world/plan/velocity", rr.Arrows3D(origins=trajectory.pos_enu_m[::every],
                                            vectors=trajectory.vel_enu_mps[::every], colors=[(255, 0, 255)])),
    ):
        rec.log(path, archetype, static=True)


def log_map(rec: rr.RecordingStream, world_map: WorldMap, world: World) -> None:
    """The world frame, the raw blocks (solid, their map colours), the inflated blocks and the boundary (wireframe)."""
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    if world_map.blocks:
        rec.log("world/map/obstacles", rr.Boxes3D(
            mins=world_map.blocks_min_m, sizes=world_map.blocks_max_m - world_map.blocks_min_m,
            colors=[(*block.rgb, _OBSTACLE_ALPHA) for block in world_map.blocks], fill_mode="solid"), static=True)
        rec.log("world/map/inflated", rr.Boxes3D(
            mins=world.inflated_min_m, sizes=world.inflated_max_m - world.inflated_min_m, colors=[_INFLATED_RGBA],
            fill_mode="majorwireframe"), static=True)
    boundary = world_map.boundary
    rec.log("world/map/boundary", rr.Boxes3D(mins=[boundary.min_m], sizes=[boundary.max_m - boundary.min_m],
                                             fill_mode="majorwireframe"), static=True)


def _log_tree_growth(rec: rr.RecordingStream, plan: FlightPlan) -> None:
    """Replay the trees' events in iteration order; log all edges about every 1/TREE_SNAPSHOTS of the run.

    The last snapshot, the finished tree, is also logged at sim_time 0 for the flight's timeline.
    """
    events = sorted(((event.iteration, side, event) for side, tree in enumerate(plan.trees) for event in tree.events),
                    key=lambda entry: (entry[0], entry[1]))
    if not events:
        return
    parents = [np.full(tree.size, -1, dtype=np.int64) for tree in plan.trees]
    every = max(1, events[-1][0] // TREE_SNAPSHOTS)
    next_mark = every
    for index, (iteration, side, event) in enumerate(events):
        parents[side][event.child] = event.parent
        is_last = index + 1 == len(events)
        if is_last or (events[index + 1][0] != iteration and iteration >= next_mark):
            next_mark = iteration + every
            edges = np.concatenate([_edges(tree, parent) for tree, parent in zip(plan.trees, parents, strict=True)])
            rec.set_time("plan_iter", sequence=iteration)
            rec.log("world/plan/tree", rr.LineStrips3D(edges, radii=0.01, colors=[_TREE_COLOUR]))
    rec.disable_timeline("plan_iter")
    rec.set_time("sim_time", duration=np.timedelta64(0, "ns"))
    rec.log("world/plan/tree", rr.LineStrips3D(edges, radii=0.01, colors=[_TREE_COLOUR]))
    rec.disable_timeline("sim_time")


def _edges(tree: Tree, parent: np.ndarray) -> np.ndarray:
    """(E, 2, 3) child-parent segments of the nodes that have a parent so far."""
    children = np.flatnonzero(parent >= 0)
    return np.stack([tree.pos_enu_m[children], tree.pos_enu_m[parent[children]]], axis=1)


def _log_cost(rec: rr.RecordingStream, plan: FlightPlan) -> None:
    for sample in plan.cost_history:
        rec.set_time("plan_iter", sequence=sample.iteration)
        rec.log("plan/best_cost_m", rr.Scalars(sample.cost_m))
    rec.disable_timeline("plan_iter")
