"""Fuzz the autopilot's receive path over a real socket.

    .venv/bin/python tools/fuzz_link.py [--minutes 10] [--seed 0] [--rate 3000] [--instance 79]

Starts a real `treehop-autopilot` (speed-up 1) and sends it, on its API link, datagrams for every
message id it handles (the vehicle's own handler table, imported): valid-CRC random payloads
aimed at it, the same with NaN/Inf floats, and mutated frames (truncated, wrong length byte, bit
flips, a frame with a fragment, junk). Out-of-range enums, sequence numbers and unterminated
strings come with the random payloads. A valid command in its own datagram goes every 0.5 s.
Pass: the process stays alive with no internal error, its heartbeat never pauses over 1.5 s,
every interleaved command is answered, and a command is answered afterwards. Prints a table,
then one JSON line; exit status 1 on a failure.
"""

import os

os.environ["MAVLINK20"] = "1"

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.autopilot_process import running_autopilot  # noqa: E402
from tests.link_scenarios import OPEN_MAP, START  # noqa: E402
from tests.link_scenarios.receive import attack, fuzz_frames, handled_message_ids  # noqa: E402

MAX_HEARTBEAT_GAP_S = 1.5


def fuzz(minutes: float, seed: int, rate_per_s: float, instance: int) -> dict:
    """One fuzz run; returns its figures with `passed` and, when it failed, `failure`."""
    ids = handled_message_ids()
    with running_autopilot(instance, OPEN_MAP, START, speedup=1.0) as ap:
        try:
            figures = attack(ap, fuzz_frames(np.random.default_rng(seed), ids, ap.system_id), rate_per_s,
                             minutes * 60.0)
        except AssertionError as exc:
            return {"passed": False, "failure": str(exc), "message_ids": len(ids)}
        summary = ap.stop()
    internal = re.search(r"(\d+) internal errors", summary)
    figures.update(message_ids=len(ids), internal_errors=int(internal.group(1)) if internal else None)
    problems = []
    if figures["internal_errors"] != 0:
        problems.append(f"internal errors: {summary.strip()}")
    if figures["heartbeat_gap_s"] > MAX_HEARTBEAT_GAP_S:
        problems.append(f"heartbeat paused {figures['heartbeat_gap_s']} s")
    answered, asked = (int(n) for n in figures["acks"].split("/"))
    if answered != asked:
        problems.append(f"only {figures['acks']} interleaved commands answered")
    figures["passed"] = not problems
    if problems:
        figures["failure"] = "; ".join(problems)
    return figures


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=10.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rate", type=float, default=3000.0, help="fuzz datagrams per second (wall)")
    p.add_argument("--instance", type=int, default=79)
    args = p.parse_args()
    figures = fuzz(args.minutes, args.seed, args.rate, args.instance)
    for name, value in figures.items():
        print(f"{name:<18} {value}")
    print(json.dumps(figures))
    return 0 if figures["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
