"""Soak the failsafe scenarios (reliability.md section 7, numbers 9-15) over N seeds at each speed-up, each seed on
a fresh autopilot process (PX4's open field) driven over real UDP and timed on simulated time.

    .venv/bin/python tools/soak_failsafes.py [--seeds 20] [--speedups 1,10] [--scenarios prearm,gcs_loss,...]
                                             [--instance 161] [--lock /tmp/treehop-udp.lock]

Each scenario run holds the UDP lock (--lock, "" for none) only while its autopilot runs, so other users of
the machine's ports get their turn between runs. Prints one line per run on stderr, then a table (scenario,
speed-up, seeds, passed, the figure's range over the seeds, the first failure), then one JSON line.
Exit status 1 when any run failed.
"""

import os

os.environ["MAVLINK20"] = "1"

import argparse
import fcntl
import json
import sys
import time
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tools.failsafe_scenarios import SCENARIOS, run_scenario  # noqa: E402

FIGURES = {"prearm": "worst_refusal_s", "gcs_loss": "worst_timing_error_s", "intermittent": "failsafes_from_short_gaps",
           "offboard": "offboard_loss_s", "geofence": "overshoot_m", "battery": "land_continued",
           "accuracy": "cross_track_m"}


@contextmanager
def udp_lock(path: str):
    if not path:
        yield
        return
    with open(path, "a") as handle:
        began = time.monotonic()
        fcntl.flock(handle, fcntl.LOCK_EX)
        if time.monotonic() - began > 1.0:
            print(f"  (waited {time.monotonic() - began:.0f} s for {path})", file=sys.stderr, flush=True)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def soak(name: str, speedup: float, seeds: int, instance: int, lock: str) -> dict:
    values, failures, all_figures = [], [], []
    began = time.monotonic()
    for seed in range(1, seeds + 1):
        try:
            with udp_lock(lock):
                figures = run_scenario(name, seed, speedup, instance)
        except AssertionError as exc:
            failures.append(f"seed {seed}: {(str(exc) or repr(exc)).splitlines()[0]}")
            print(f"  {name} x{speedup:g} seed {seed}: FAILED {failures[-1]}", file=sys.stderr, flush=True)
            continue
        values.append(figures[FIGURES[name]])
        all_figures.append(figures)
        print(f"  {name} x{speedup:g} seed {seed}: {figures}", file=sys.stderr, flush=True)
    return {"scenario": name, "speedup": speedup, "seeds": seeds, "passed": seeds - len(failures),
            "figure": FIGURES[name], "min": min(values) if values else None, "max": max(values) if values else None,
            "wall_s": round(time.monotonic() - began, 1), "failures": failures}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--speedups", default="1,10")
    p.add_argument("--scenarios", default=",".join(SCENARIOS))
    p.add_argument("--instance", type=int, default=161)
    p.add_argument("--lock", default="/tmp/treehop-udp.lock")
    args = p.parse_args()
    names = args.scenarios.split(",")
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        p.error(f"unknown scenario {unknown[0]!r}; choose from {', '.join(SCENARIOS)}")
    try:
        speedups = [float(s) for s in args.speedups.split(",")]
    except ValueError:
        p.error(f"--speedups {args.speedups}: give numbers separated by commas")
    rows = [soak(name, speedup, args.seeds, args.instance, args.lock) for speedup in speedups for name in names]
    print(f"{'scenario':<13} {'x':>4} {'seeds':>5} {'passed':>6}  {'figure':<26} {'min':>7} {'max':>7}  first failure")
    for r in rows:
        first = r["failures"][0] if r["failures"] else ""
        print(f"{r['scenario']:<13} {r['speedup']:>4g} {r['seeds']:>5} {r['passed']:>6}  {r['figure']:<26} "
              f"{r['min']!s:>7} {r['max']!s:>7}  {first}")
    print(json.dumps({f"{r['scenario']}@{r['speedup']:g}": {k: v for k, v in r.items() if k != "scenario"}
                      for r in rows}))
    return 0 if all(r["passed"] == r["seeds"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
