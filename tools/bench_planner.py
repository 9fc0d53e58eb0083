"""Benchmark the planner: `paper` and `best` against a reference shortest path and OMPL's planners.

Problems: every shipped map, the course maps in --course-maps (default maps/course)
(map1 from behind the slab to the far side of the window wall, map4 with the course's start and goal),
and five seeded forests of 60-200 trees. Per problem and seed:
  paper   the seed paper's RRT* at its adaptive iteration count;
  best    the best configuration with a 1 s budget (and no iteration cap that binds);
  default `best` as `treehop-gcs plan` runs it: until the solution has converged;
  AORRTC, BITstar, RRTConnect, RRTstar: OMPL's (PyPI `ompl`, optional) with the same validity rule,
          margin and 1 s budget, plus a second run that stops at the first solution, for the time to it;
          their `short` is the 1 s path after OMPL's PathSimplifier (tools/bench_ompl.py).
Lengths are divided by the reference: a visibility graph over points on the inflated boxes' edges,
Dijkstra, string-pulling and sliding each vertex along its edge (tools/reference_path.py).
Prints a table, then one JSON line.

    .venv/bin/python tools/bench_planner.py [--seeds 20] [--quick] [--no-ompl] [--planners best AORRTC ...]
                                            [--problems map4 forest60 ...] [--course-maps DIR]
"""

import argparse
import json
import math
import os
import pathlib
import statistics
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
PROJECT_ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(PROJECT_ROOT))

import numpy as np  # noqa: E402

from gcs.planning import PlanOptions, plan_flight  # noqa: E402
from sim.errors import UserError  # noqa: E402
from sim.world import World, WorldMap, load_map, parse_map  # noqa: E402
from sim.world.forest import ForestSpec, forest_map_text  # noqa: E402
from tools import bench_ompl  # noqa: E402
from tools.reference_path import shortest_reference  # noqa: E402

MARGIN_M = 0.5
BUDGET_S = 1.0
FOREST_TREES = (60, 95, 130, 165, 200)
COURSE_ENDPOINTS = {
    "map1": ((5.0, 17.5, 2.0), (5.0, -3.0, 3.5)),
    "map4": (
        (7.954360487979886, 6.822833826909669, 1.058209137433761),
        (44.304797815557095, 29.328280798754054, 4.454834705539382),
    ),
}


OURS = ("paper", "best", "default")
PLANNERS = OURS + bench_ompl.PLANNERS


Problem = tuple[str, WorldMap, np.ndarray, np.ndarray]


def problems(shared: pathlib.Path = PROJECT_ROOT / "maps" / "course") -> list[Problem]:
    """(name, map, start, goal) for every benchmark problem; the course maps from `shared` when there."""
    found = []
    for path in sorted((PROJECT_ROOT / "maps").glob("*.txt")):
        world_map = load_map(path)
        found.append((path.stem, world_map, world_map.start_enu_m, world_map.goal_enu_m))
    for name, (start, goal) in COURSE_ENDPOINTS.items():
        if (shared / f"{name}.txt").is_file():
            found.append((name, load_map(shared / f"{name}.txt"), np.array(start), np.array(goal)))
    for seed, trees in enumerate(FOREST_TREES, start=1):
        world_map = forest_problem(trees, seed)
        found.append((f"forest{trees}", world_map, world_map.start_enu_m, world_map.goal_enu_m))
    return found


def forest_problem(trees: int, seed: int) -> WorldMap:
    """A seeded forest whose floor area grows with the tree count (about 12 m^2 a tree)."""
    width_m = 24.0 + 0.06 * trees
    length_m = 12.0 * trees / width_m
    spec = ForestSpec(size_m=(round(length_m, 1), round(width_m, 1), 7.0), trees=trees)
    return parse_map(forest_map_text(spec, np.random.default_rng(seed)), path=f"forest{trees}")


def run_ours(world_map: WorldMap, start, goal, planner: str, seed: int) -> dict:
    budget = {"time_budget_s": BUDGET_S, "max_iterations": 100_000} if planner == "best" else {}
    name = "best" if planner == "default" else planner
    began_s = time.perf_counter()
    try:
        stats = plan_flight(
            world_map, start, goal, PlanOptions(planner=name, seed=seed, margin_m=MARGIN_M, **budget)
        ).stats
    except UserError as error:
        return {"ok": False, "error": str(error)}
    return {
        "ok": True, "first_s": stats.time_to_first_solution_s, "planning_s": stats.planning_time_s,
        "total_s": time.perf_counter() - began_s, "raw_m": stats.raw_length_m, "short_m": stats.short_length_m,
        "trajectory_m": stats.trajectory_length_m, "iterations": stats.iterations,
    }


def summarise(runs: list[dict], reference_m: float) -> dict:
    good = [r for r in runs if r["ok"]]
    row = {"success": len(good) / len(runs) if runs else math.nan, "crashed": sum(1 for r in runs if r.get("crashed"))}
    for key in ("first_s", "planning_s", "total_s"):
        values = [r[key] for r in good if r.get(key) is not None]
        row[f"{key}_median"] = statistics.median(values) if values else math.nan
        if key == "first_s":
            row["first_s_p90"] = float(np.percentile(values, 90)) if values else math.nan
    for key in ("raw_m", "short_m", "trajectory_m"):
        values = [r[key] / reference_m for r in good if key in r]
        row[f"{key}_ratio"] = statistics.median(values) if values else math.nan
    return row


def bench_problem(name: str, world_map: WorldMap, start, goal, seeds: int, planners: list[str]) -> dict:
    world = World(world_map, MARGIN_M)
    began_s = time.perf_counter()
    reference = shortest_reference(world, start, goal)
    result = {
        "problem": name,
        "blocks": len(world_map.blocks),
        "reference_m": reference.length_m if reference else math.nan,
        "reference_s": time.perf_counter() - began_s,
    }
    reference_m = result["reference_m"]
    for planner in planners:
        if planner in OURS:
            runs = [run_ours(world_map, start, goal, planner, seed) for seed in range(seeds)]
        else:
            runs = bench_ompl.runs(world, start, goal, planner, BUDGET_S, seeds)
        result[planner] = summarise(runs, reference_m)
    return result


COLUMNS = [
    ("success", "ok", "{:.0%}"),
    ("first_s_median", "first", "{:.3f}"),
    ("first_s_p90", "p90", "{:.3f}"),
    ("planning_s_median", "plan s", "{:.2f}"),
    ("raw_m_ratio", "raw", "{:.3f}"),
    ("short_m_ratio", "short", "{:.3f}"),
    ("trajectory_m_ratio", "traj", "{:.3f}"),
]


def table(results: list[dict]) -> str:
    header = f"{'problem':<11} {'blocks':>6} {'ref m':>7}  {'planner':<10} "
    header += " ".join(f"{label:>7}" for _, label, _ in COLUMNS)
    lines = [header, "-" * len(header)]
    for result in results:
        for planner in PLANNERS:
            if planner not in result:
                continue
            row = result[planner]
            cells = " ".join(
                f"{(fmt.format(row[key]) if key in row and not _nan(row[key]) else '-'):>7}" for key, _, fmt in COLUMNS
            )
            name = f"{result['problem']:<11} {result['blocks']:>6} {result['reference_m']:>7.2f}"
            lines.append(f"{name}  {planner:<10} {cells}")
    return "\n".join(lines)


def _nan(value) -> bool:
    return isinstance(value, float) and math.isnan(value)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Benchmark the RRT* planner against a reference and OMPL's planners.",
                                     allow_abbrev=False)
    parser.add_argument("--seeds", type=int, default=20, help="seeds per problem and planner (default 20)")
    parser.add_argument("--quick", action="store_true", help="3 seeds: a smoke run of a few minutes")
    parser.add_argument("--no-ompl", action="store_true", help="skip OMPL even when it is installed")
    parser.add_argument("--planners", nargs="*", choices=PLANNERS, help="only these planners (default: all)")
    parser.add_argument("--problems", nargs="*", help="only these problems (names as in the table)")
    parser.add_argument("--course-maps", type=pathlib.Path, default=PROJECT_ROOT / "maps" / "course",
                        metavar="DIR", help="folder with the course's map1.txt and map4.txt (default maps/course)")
    args = parser.parse_args(argv)
    seeds = 3 if args.quick else args.seeds
    with_ompl = not args.no_ompl and bench_ompl.available()
    planners = [p for p in (args.planners or PLANNERS) if p in OURS or with_ompl]
    if with_ompl and bench_ompl.missing_planners():
        print(f"the installed OMPL lacks {', '.join(bench_ompl.missing_planners())}", file=sys.stderr)
        planners = [p for p in planners if p not in bench_ompl.missing_planners()]
    chosen = [p for p in problems(args.course_maps) if not args.problems or p[0] in args.problems]
    results = []
    for name, world_map, start, goal in chosen:
        results.append(bench_problem(name, world_map, start, goal, seeds, planners))
        print(f"{name}: done", file=sys.stderr, flush=True)
    print(f"seeds {seeds}, margin {MARGIN_M} m, best and OMPL budget {BUDGET_S} s; lengths / reference; times in s;"
          " OMPL's short: PathSimplifier.simplifyMax of its 1 s path")
    print(table(results))
    print(json.dumps({"benchmark": "planner", "seeds": seeds, "ompl": with_ompl, "results": results}, allow_nan=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
