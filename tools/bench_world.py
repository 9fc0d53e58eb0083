"""Benchmark World's exact segment checks on a 200-obstacle forest (100 trees: trunk + canopy).

    python tools/bench_world.py [--repeats 5] [--seed 0]

Prints a table, then one JSON line. Segments are planner-like: a free start point and a
step of --length metres in a random direction, clipped to stay inside the shrunk boundary. The
figure of merit is segment-box tests per second in batch (segments x obstacles / wall time);
single calls show the per-call overhead.
"""

from __future__ import annotations

import argparse
import functools
import json
import time

import numpy as np

from sim.world import World, parse_map
from sim.world.forest import ForestSpec, forest_map_text

BATCH_SIZES = (100, 1_000, 10_000, 100_000)
SINGLE_CALLS = 1_000
FOREST = ForestSpec(size_m=(50.0, 40.0, 8.0), trees=100)


def planner_like_segments(world: World, rng: np.random.Generator, count: int, length_m: float):
    starts = world.sample_free(rng, count)
    directions = rng.normal(size=(count, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    # Kept inside the shrunk boundary so that every segment reaches the obstacle test.
    inset_m = 1e-6
    ends = np.clip(starts + length_m * directions, world.free_min_m + inset_m, world.free_max_m - inset_m)
    return starts, ends


def best_time_s(call, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        begin = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - begin)
    return best


def measure(world: World, rng: np.random.Generator, repeats: int, length_m: float) -> list[dict]:
    """One row of segment_free called once per segment, then one row per segments_free batch size."""
    boxes = len(world.blocks)
    a, b = planner_like_segments(world, rng, SINGLE_CALLS, length_m)
    seconds = best_time_s(lambda: [world.segment_free(a[i], b[i]) for i in range(SINGLE_CALLS)], repeats)
    rows = [_row("segment_free", SINGLE_CALLS, boxes, seconds, world.segments_free(a, b))]
    for count in BATCH_SIZES:
        a, b = planner_like_segments(world, rng, count, length_m)
        seconds = best_time_s(functools.partial(world.segments_free, a, b), repeats)
        rows.append(_row("segments_free", count, boxes, seconds, world.segments_free(a, b)))
    return rows


def _row(call: str, segments: int, boxes: int, seconds: float, free: np.ndarray) -> dict:
    return {
        "call": call, "segments": segments, "obstacles": boxes, "seconds": seconds,
        "us_per_segment": 1e6 * seconds / segments, "segment_box_tests_per_s": segments * boxes / seconds,
        "free_share": float(free.mean()),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="best of this many runs per batch size")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--length", type=float, default=1.5, help="segment length, m (the planner's step)")
    args = parser.parse_args()
    world = World(parse_map(forest_map_text(FOREST, np.random.default_rng(args.seed))))
    rows = measure(world, np.random.default_rng(args.seed + 1), args.repeats, args.length)
    print(f"{'call':<14} {'segments':>9} {'obstacles':>9} {'us/segment':>11} {'Mtests/s':>9} {'free':>6}")
    for row in rows:
        print(f"{row['call']:<14} {row['segments']:>9} {row['obstacles']:>9} {row['us_per_segment']:>11.3f} "
              f"{row['segment_box_tests_per_s'] / 1e6:>9.1f} {row['free_share']:>6.2f}")
    batch = max(rows[1:], key=lambda r: r["segment_box_tests_per_s"])
    print(json.dumps({
        "benchmark": "world_segments", "obstacles": batch["obstacles"], "segment_length_m": args.length,
        "best_batch_segments": batch["segments"], "segment_box_tests_per_s": round(batch["segment_box_tests_per_s"]),
        "us_per_segment_batch": round(batch["us_per_segment"], 4),
        "us_per_segment_single": round(rows[0]["us_per_segment"], 2),
        "rows": rows,
    }))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
