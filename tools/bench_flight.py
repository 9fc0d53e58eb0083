"""Benchmark whole flights: `treehop-gcs fly --spawn-autopilot` on every shipped map, mission and offboard.

For each: wall time of the fly command, simulated flight time, achieved speed-up (simulated time
from take-off to landed over the wall time it took), tracking RMS and maximum, minimum clearance, and
planned versus flown length. Prints a table, then one JSON line.

    .venv/bin/python tools/bench_flight.py [--speedup 20] [--maps maps/forest.txt ...] [--modes mission offboard]
                                           [--wind SPEED] [--wind-from DEG] [--turbulence SIGMA]

With --wind every flight flies in that wind (m/s, from --wind-from, default the west, with
--turbulence m/s of gusts, default 0.5) through `treehop-gcs fly --wind`; tracking and clearance
are then the truth's (the autopilot's report), and the estimator's position error is listed too.
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

PROJECT_ROOT = pathlib.Path(__file__).resolve().parent.parent
MARGIN_M = 0.5


def fly(map_path: pathlib.Path, mode: str, speedup: float, instance: int, run_dir: pathlib.Path,
        wind: str | None) -> dict:
    argv = [sys.executable, "-m", "gcs", "fly", str(map_path), "--spawn-autopilot", "--speedup", str(speedup),
            "--instance", str(instance), "--mode", mode, "--run-dir", str(run_dir), "--seed", "1"]
    argv += [] if wind is None else ["--wind", wind]
    started_s = time.monotonic()
    result = subprocess.run(argv, cwd=PROJECT_ROOT, capture_output=True, text=True,
                            env={**os.environ, "MAVLINK20": "1"})
    wall_s = time.monotonic() - started_s
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    return {
        "map": map_path.stem,
        "mode": mode,
        "exit": result.returncode,
        "wall_s": wall_s,
        "flight_time_s": summary.get("flight_time_s", float("nan")),
        "achieved_speedup": summary.get("achieved_speedup", float("nan")),
        "tracking_rms_m": summary.get("tracking_rms_m", float("nan")),
        "tracking_max_m": summary.get("tracking_max_m", float("nan")),
        "min_clearance_m": summary.get("min_clearance_m", float("nan")),
        "planned_length_m": summary.get("planned_length_m", float("nan")),
        "flown_length_m": summary.get("flown_length_m", float("nan")),
        "collisions": summary.get("collisions", -1),
        "estimator_rms_m": summary.get("estimator_error_rms_m") or float("nan"),
        "estimator_max_m": summary.get("estimator_error_max_m") or float("nan"),
        "reached_goal": summary.get("reached_goal", False),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--speedup", type=float, default=20.0)
    parser.add_argument("--maps", nargs="*", type=pathlib.Path, default=sorted((PROJECT_ROOT / "maps").glob("*.txt")))
    parser.add_argument("--modes", nargs="*", default=["mission", "offboard"], choices=["mission", "offboard"])
    parser.add_argument("--wind", type=float, help="wind speed, m/s (default calm)")
    parser.add_argument("--wind-from", type=float, default=270.0, help="where the wind comes from, degrees")
    parser.add_argument("--turbulence", type=float, default=0.5, help="gust standard deviation, m/s")
    args = parser.parse_args()
    wind = None if args.wind is None else f"{args.wind:g},{args.wind_from:g},{args.turbulence:g}"
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for i, map_path in enumerate(args.maps):
            for j, mode in enumerate(args.modes):
                rows.append(fly(map_path.resolve(), mode, args.speedup, 60 + 2 * i + j,
                                pathlib.Path(scratch) / f"{i}-{mode}", wind))
    columns = ["map", "mode", "exit", "wall_s", "flight_time_s", "achieved_speedup", "tracking_rms_m", "tracking_max_m",
               "min_clearance_m", "planned_length_m", "flown_length_m", "collisions", "reached_goal", "estimator_rms_m",
               "estimator_max_m"]
    print("  ".join(f"{c:>16}" for c in columns))
    for row in rows:
        print("  ".join(f"{row[c]:>16.3f}" if isinstance(row[c], float) else f"{row[c]!s:>16}" for c in columns))
    targets = {
        "no_collision": all(r["collisions"] == 0 for r in rows),
        "tracking_max_below_half_margin": all(r["tracking_max_m"] < MARGIN_M / 2 for r in rows),
        "speedup_at_least_90pct": all(r["achieved_speedup"] >= 0.9 * args.speedup for r in rows),
    }
    print(json.dumps({"benchmark": "flight", "requested_speedup": args.speedup, "wind": wind, "cases": rows,
                      "targets_met": targets}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
