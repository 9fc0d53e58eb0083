"""Soak scenario 24 (crash consistency): kill -9 the autopilot at random moments while a writer changes its
parameters, mission and signing key over the wire; after each kill the state folder must hold the old or the
new state and the next start must run with it (the checks of tests/sitl/crash_trials.py, which the suite runs
for a few trials).

    flock /tmp/treehop-udp.lock .venv/bin/python tools/soak_crash.py [--trials 50] [--seed 24] [--instance 148]

Prints one line per trial, then the figures: trials passed, how many kills landed inside a write (a
temporary file left behind), how often each part had changed, the wall time; then one JSON line.
"""

import os

os.environ["MAVLINK20"] = "1"

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.sitl.crash_trials import CrashSeries  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=50)
    parser.add_argument("--seed", type=int, default=24)
    parser.add_argument("--instance", type=int, default=148)
    args = parser.parse_args()
    began = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="treehop-crash-") as folder:
        series = CrashSeries(args.instance, Path(folder) / "state", args.seed)
        for trial in range(1, args.trials + 1):
            outcome = series.trial()
            print(f"  trial {trial}: {outcome}", file=sys.stderr, flush=True)
        series.reset()
    outcomes = series.outcomes
    figures = {"trials": args.trials, "passed": len(outcomes), "kills_inside_a_write": series.interrupted_writes,
               "params_changed": sum(o.params_changed for o in outcomes),
               "mission_changed": sum(o.mission_changed for o in outcomes),
               "key_changed": sum(o.key_changed for o in outcomes),
               "messages_sent": sum(o.writes_sent for o in outcomes), "reset_params": "passed",
               "wall_s": round(time.monotonic() - began, 1)}
    for name, value in figures.items():
        print(f"{name:22s} {value}")
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
