"""Soak the bad-link scenarios: each over N seeds through the real treehop-link against the real autopilot.

    .venv/bin/python tools/soak_link.py [--seeds 20] [--scenarios mission_500,parameters,...]
                                        [--flood-seconds 60] [--instance 70] [--speedup 10]

The scenarios are those of the sitl suite (tests/link_scenarios: reliability.md section 7, numbers
1, 2, 4, 7, 8 under LP(20, 25) at speed-up 10, or --speedup: 1 runs them as against PX4 at real
time), plus the flood (number 19: 20,000 junk datagrams a second, speed-up 1) at its full length.
Prints a table (scenario, seeds, passed, the figure over the seeds, the first failure), then one
JSON line.
"""

import os

os.environ["MAVLINK20"] = "1"

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.link_scenarios import SCENARIOS, SPEEDUP, flood, run_scenario  # noqa: E402


def soak(name: str, seeds: int, instance: int, flood_seconds: float, speedup: float) -> dict:
    figure = "rate" if name == "flood" else SCENARIOS[name].figure
    values, failures = [], []
    began = time.monotonic()
    for seed in range(1, seeds + 1):
        try:
            figures = flood(seed, instance, flood_seconds) if name == "flood" else \
                run_scenario(name, seed, instance, speedup)
        except AssertionError as exc:
            failures.append(f"seed {seed}: {str(exc).splitlines()[0]}")
            continue
        values.append(figures[figure])
        print(f"  {name} seed {seed}: {figures}", file=sys.stderr, flush=True)
    return {"scenario": name, "seeds": seeds, "passed": seeds - len(failures), "figure": figure,
            "min": min(values) if values else None, "max": max(values) if values else None,
            "wall_s": round(time.monotonic() - began, 1), "failures": failures}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--scenarios", default=",".join([*SCENARIOS, "flood"]))
    p.add_argument("--flood-seconds", type=float, default=60.0)
    p.add_argument("--instance", type=int, default=70)
    p.add_argument("--speedup", type=float, default=SPEEDUP,
                   help=f"the autopilot's and the relay's speed-up (default {SPEEDUP:g}; the flood keeps its own)")
    args = p.parse_args()
    names = args.scenarios.split(",")
    unknown = [n for n in names if n != "flood" and n not in SCENARIOS]
    if unknown:
        p.error(f"unknown scenario {unknown[0]!r}; choose from {', '.join([*SCENARIOS, 'flood'])}")
    rows = [soak(name, args.seeds, args.instance, args.flood_seconds, args.speedup) for name in names]
    print(f"{'scenario':<16} {'seeds':>5} {'passed':>6}  {'figure':<18} {'min':>8} {'max':>8}  first failure")
    for r in rows:
        first = r["failures"][0] if r["failures"] else ""
        print(f"{r['scenario']:<16} {r['seeds']:>5} {r['passed']:>6}  {r['figure']:<18} "
              f"{r['min']!s:>8} {r['max']!s:>8}  {first}")
    print(json.dumps({r["scenario"]: {k: v for k, v in r.items() if k != "scenario"} for r in rows}))
    return 0 if all(r["passed"] == r["seeds"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
