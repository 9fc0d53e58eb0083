"""Benchmark sweeps: flights per minute on this machine, on the local process pool and on a local Dask
cluster (LocalCluster, worker processes on loopback), for the same config; and whether the two tables
agree (they must, but for the wall-clock columns). Prints a table, then one JSON line.

    .venv/bin/python tools/bench_sweep.py [--config sweeps/example.toml] [--workers N] [--no-cluster] [--quick]

--quick sweeps the tests' tiny config (4 short flights) instead. The local pool's wall time includes
starting its worker processes; the cluster's start-up is listed apart, and counted in the last column.
"""

import argparse
import json
import os
import pathlib
import sys
import time

os.environ.setdefault("MAVLINK20", "1")

PROJECT_ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(PROJECT_ROOT))

from sweep.command import local_workers  # noqa: E402
from sweep.config import load_sweep  # noqa: E402
from sweep.runner import run_cluster, run_local  # noqa: E402
from sweep.table import COLUMNS, WALL_CLOCK_COLUMNS, cell  # noqa: E402

QUICK_CONFIG = PROJECT_ROOT / "tests" / "fixtures" / "sweep" / "tiny.toml"


def timed(label: str, run, jobs) -> dict:
    started_s = time.monotonic()
    rows = run(jobs)
    wall_s = time.monotonic() - started_s
    flights = len(rows)
    return {"engine": label, "flights": flights, "wall_s": wall_s, "flights_per_min": 60.0 * flights / wall_s,
            "reached": sum(bool(row["reached_goal"]) for row in rows),
            "mean_flight_wall_s": sum(float(row["wall_time_s"]) for row in rows) / flights, "rows": rows}


def same_table(a: list[dict], b: list[dict]) -> bool:
    compared = [c for c in COLUMNS if c not in WALL_CLOCK_COLUMNS]
    return [[cell(row[c]) for c in compared] for row in a] == [[cell(row[c]) for c in compared] for row in b]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", type=pathlib.Path, default=PROJECT_ROOT / "sweeps" / "example.toml")
    parser.add_argument("--workers", type=int, default=local_workers())
    parser.add_argument("--no-cluster", action="store_true", help="only the local pool")
    parser.add_argument("--quick", action="store_true", help="the tests' tiny sweep (4 short flights)")
    args = parser.parse_args()
    config = load_sweep(QUICK_CONFIG if args.quick else args.config)
    jobs = config.jobs
    print(f"{config.path}: {config.describe()}, {args.workers} workers", file=sys.stderr, flush=True)
    results = [timed(f"local pool ({args.workers})", lambda j: run_local(j, args.workers, lambda row: None), jobs)]
    if not args.no_cluster:
        from distributed import LocalCluster

        started_s = time.monotonic()
        with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None) as cluster:
            startup_s = time.monotonic() - started_s
            results.append(timed(f"dask LocalCluster ({args.workers})",
                                 lambda j: run_cluster(cluster.scheduler_address, j, lambda row: None), jobs))
        results[-1]["startup_s"] = startup_s
    identical = all(same_table(results[0]["rows"], r["rows"]) for r in results[1:])
    for r in results:
        r["flights_per_min_with_startup"] = 60.0 * r["flights"] / (r["wall_s"] + r.get("startup_s", 0.0))
    print(f"{'engine':<24} {'flights':>7} {'wall s':>8} {'flights/min':>12} {'reached':>8} {'s/flight':>9} "
          f"{'start-up s':>10} {'with it /min':>12}")
    for r in results:
        startup = f"{r['startup_s']:.1f}" if "startup_s" in r else "in wall"
        print(f"{r['engine']:<24} {r['flights']:>7} {r['wall_s']:>8.1f} {r['flights_per_min']:>12.1f} "
              f"{r['reached']:>8} {r['mean_flight_wall_s']:>9.2f} {startup:>10} "
              f"{r['flights_per_min_with_startup']:>12.1f}")
    if len(results) > 1:
        print(f"tables identical but for the wall clock: {identical}")
    summary = [{k: v for k, v in r.items() if k != "rows"} for r in results]
    print(json.dumps({"benchmark": "sweep", "config": str(config.path), "cores": local_workers(),
                      "identical": identical, "results": summary}))
    return 0 if identical else 1


if __name__ == "__main__":
    sys.exit(main())
