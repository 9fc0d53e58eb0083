"""Benchmark the autopilot over LP(20, 25): 20 % loss each way, 50 ms +- 25 ms, through the real treehop-link.

    .venv/bin/python tools/bench_lossy_link.py [--instance 18] [--seed 1]

Measures, in simulated seconds at speed-up 10 (the relay delays in simulated time, so these are
the times a real link with those impairments would take):
- a 1000-item mission upload as a ground station retries it (MISSION_COUNT resent, each request answered);
- the full parameter list (PARAM_REQUEST_LIST, then each missing index by PARAM_REQUEST_READ, as QGC);
  it includes the 1 s of silence that tells the client the list has ended;
- COMMAND_LONG -> COMMAND_ACK over 50 commands, each resent every 0.5 s until answered (median, p99).
tools/bench_link.py prints these rows with its own; alone it prints them and one JSON line.
"""

import os

os.environ["MAVLINK20"] = "1"

import argparse
import json
import statistics
import sys
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.autopilot_process import running_autopilot  # noqa: E402
from tests.link_process import LinkClient, running_link  # noqa: E402
from tests.link_scenarios import LP_DROP_PCT, LP_JITTER_MS, OPEN_MAP, SPEEDUP, START  # noqa: E402
from tests.link_scenarios.mission import every, mission_items, upload  # noqa: E402
from tests.link_scenarios.params_commands import param_table  # noqa: E402

M = mavlink
UPLOAD_ITEMS = 1000
UPLOAD_DEADLINE_S = 900.0  # one item at a time over a 100 ms round trip that fails 36 % of the time
COMMANDS = 50
COMMAND_RETRY_S = 0.5


def ack_latencies_s(client: LinkClient, target: tuple[int, int]) -> list[float]:
    """Simulated seconds from a command's first send to its ACK, resending it as MAVSDK does."""
    latencies = []
    for _ in range(COMMANDS):
        msg = M.MAVLink_command_long_message(*target, M.MAV_CMD_GET_MESSAGE_INTERVAL, 0,
                                             M.MAVLINK_MSG_ID_ATTITUDE, 0, 0, 0, 0, 0, 0)
        sent_s = client.sim_time_s
        ack = client.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == M.MAV_CMD_GET_MESSAGE_INTERVAL,
                              sim_timeout_s=5.0, poke=every(client, COMMAND_RETRY_S, msg))
        assert ack is not None, "a command was never acknowledged over LP(20, 25)"
        latencies.append(client.sim_time_s - sent_s)
    return sorted(latencies)


def results(instance: int, seed: int) -> tuple[list[tuple[str, str, str]], dict]:
    """(table rows (measure, value, target), JSON fields)."""
    with running_autopilot(instance, OPEN_MAP, START, speedup=SPEEDUP) as ap, \
            running_link(ap, LP_DROP_PCT, LP_JITTER_MS, seed) as link:
        client = LinkClient(link)
        try:
            target = (ap.system_id, 1)
            result, requests, upload_s = upload(client, target, mission_items(target, UPLOAD_ITEMS),
                                              deadline_s=UPLOAD_DEADLINE_S)
            assert result == M.MAV_MISSION_ACCEPTED, f"the lossy upload was answered {result}"
            started_s = client.sim_time_s
            params = len(param_table(client, target))
            params_s = client.sim_time_s - started_s
            latencies = ack_latencies_s(client, target)
        finally:
            client.close()
    median_s = statistics.median(latencies)
    p99_s = latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))]
    rows = [
        (f"LP(20,25): {UPLOAD_ITEMS}-item upload (sim)", f"{upload_s:.1f} s", f"max {max(requests.values())} "
         "requests of one item (<= 6)"),
        (f"LP(20,25): {params} parameters download (sim)", f"{params_s:.1f} s", "complete, stable count"),
        ("LP(20,25): command ACK median / p99 (sim)", f"{median_s * 1e3:.0f}/{p99_s * 1e3:.0f} ms",
         f"resent every {COMMAND_RETRY_S} s"),
    ]
    fields = {"lossy_upload_1000_s": round(upload_s, 2), "lossy_max_requests": max(requests.values()),
              "lossy_params_s": round(params_s, 2), "lossy_params": params,
              "lossy_ack_median_ms": round(median_s * 1e3, 1), "lossy_ack_p99_ms": round(p99_s * 1e3, 1)}
    return rows, fields


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--instance", type=int, default=18)
    p.add_argument("--seed", type=int, default=1, help="the relay's seed")
    args = p.parse_args()
    rows, fields = results(args.instance, args.seed)
    for name, value, target in rows:
        print(f"{name:<44} {value:>12}  {target}")
    print(json.dumps(fields))
    return 0


if __name__ == "__main__":
    sys.exit(main())
