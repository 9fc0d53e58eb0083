"""Benchmark the autopilot on the wire: command latency, parameter download, stream rates, loop rate.

    .venv/bin/python tools/bench_link.py [--instance 19] [--map maps/open.txt] [--commands 300]

Runs the real `treehop-autopilot` process and measures, with pymavlink clients over loopback UDP:
- COMMAND_LONG -> COMMAND_ACK latency at speed-up 1 (median, p99), wall clock;
- full PARAM_REQUEST_LIST download time at speed-up 1;
- every API-link stream's rate over 30 s of simulated time at speed-up 10, against PX4's rate;
- the simulation rate achieved (simulated seconds per wall second / requested speed-up) at
  speed-up 1, 10 and 20 while hovering, with two clients (GCS link and API link) reading all telemetry;
- the in-process cost of one vehicle step (physics + control + telemetry) while hovering;
- mission upload and download of 100 and 1000 items, and mission versus offboard tracking of a
  planner trajectory (tools/bench_mission_link.py, which also runs alone);
- over LP(20, 25): 1000-item upload, parameter download, command ACK p99 (tools/bench_lossy_link.py).
Prints a table, then one JSON line. Targets: ACK median <= 5 ms, download <= 1 s, streams
within 5 %, loop rate 1.00 at speed-up 1 and 10; 1000 items <= 2 s each way; mission tracking
within 1.5x of offboard.
"""

import os

os.environ["MAVLINK20"] = "1"

import argparse
import json
import math
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from autopilot.telemetry.streams import MODE_STREAMS, ONBOARD_RATES_HZ  # noqa: E402
from sim.mavlink import px4_ports  # noqa: E402
from tools import bench_lossy_link, bench_mission_link  # noqa: E402

M = mavlink
NAN = math.nan


def start(instance: int, map_path: Path, speedup: float) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "autopilot", "--map", str(map_path), "--instance", str(instance),
                             "--speedup", str(speedup)], cwd=ROOT, stderr=subprocess.PIPE, text=True)
    return proc


def stop(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=20)
    return err.strip()


def api_client(instance: int):
    mav = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{px4_ports(instance).api_remote}", source_system=245, source_component=190
    )
    mav.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)  # a slow reader must not lose messages
    if mav.wait_heartbeat(timeout=20) is None:
        raise SystemExit("no heartbeat from the autopilot")
    return mav


def ack_latencies_ms(mav, system_id: int, count: int) -> list[float]:
    latencies = []
    for i in range(count):
        # A distinct speed each time, so no command is a retransmission of the one before.
        speed = 1.0 + (i % 50) * 0.1
        sent = time.perf_counter()
        mav.mav.command_long_send(system_id, 1, M.MAV_CMD_DO_CHANGE_SPEED, 0, 1, speed, -1, 0, NAN, NAN, NAN)
        while True:
            ack = mav.recv_match(type="COMMAND_ACK", blocking=True, timeout=2)
            if ack is None:
                raise SystemExit("a COMMAND_ACK did not arrive within 2 s")
            if ack.command == M.MAV_CMD_DO_CHANGE_SPEED:
                break
        latencies.append((time.perf_counter() - sent) * 1e3)
    return latencies


def param_download_s(mav, system_id: int) -> tuple[float, int]:
    seen: set[int] = set()
    count = None
    started = time.perf_counter()
    mav.mav.param_request_list_send(system_id, 1)
    while count is None or len(seen) < count:
        msg = mav.recv_match(type="PARAM_VALUE", blocking=True, timeout=3)
        if msg is None:
            raise SystemExit(f"parameter download stalled at {len(seen)}/{count}")
        count = msg.param_count
        seen.add(msg.param_index)
    return time.perf_counter() - started, count


def stream_rates(mav, sim_seconds: float) -> dict[str, float]:
    arrivals: dict[str, list[float]] = {}
    clock = start_s = None
    while True:
        msg = mav.recv_match(blocking=True, timeout=2)
        if msg is None:
            raise SystemExit("telemetry stopped")
        if msg.get_type() == "ATTITUDE":
            clock = msg.time_boot_ms / 1e3
            start_s = clock if start_s is None else start_s
        if clock is None:
            continue
        if clock - start_s >= sim_seconds:
            break
        stamp = getattr(msg, "time_boot_ms", None)
        arrivals.setdefault(msg.get_type(), []).append(clock if stamp is None else stamp / 1e3)
    return {name: (len(t) - 1) / (t[-1] - t[0]) for name, t in arrivals.items() if len(t) > 2}


class Drain(threading.Thread):
    """A second client on the GCS link (udpout to 18570+I) that reads everything, as a ground station does."""

    def __init__(self, instance: int) -> None:
        super().__init__(daemon=True)
        self._mav = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{px4_ports(instance).gcs_bind}", source_system=255, source_component=190
        )
        self.count = 0
        self.running = True

    def run(self) -> None:
        last_heartbeat = 0.0
        while self.running:
            if time.monotonic() - last_heartbeat > 0.5:
                self._mav.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                last_heartbeat = time.monotonic()
            if self._mav.recv_match(blocking=True, timeout=0.1) is not None:
                self.count += 1


def loop_rate(mav, wall_seconds: float, speedup: float) -> float:
    """Simulated seconds per wall second, divided by the requested speed-up (1.0 = keeps its rate).

    The slope of simulated time against arrival time over every ATTITUDE received, so a reader
    that is late for a moment does not bend the result.
    """
    while mav.recv_match(blocking=False) is not None:
        pass  # what queued up before the measurement started would count as simulated time for free
    wall, sim = [], []
    deadline = time.perf_counter() + wall_seconds
    while time.perf_counter() < deadline:
        msg = mav.recv_match(type="ATTITUDE", blocking=True, timeout=2)
        if msg is None:
            raise SystemExit("telemetry stopped")
        wall.append(time.perf_counter())
        sim.append(msg.time_boot_ms / 1e3)
    return statistics.linear_regression(wall, sim).slope / speedup


def step_cost_us(seconds: float = 10.0) -> float:
    """In process: mean wall time of one vehicle step while hovering after a takeoff."""
    from tests.autopilot_process import in_process_vehicle

    vehicle = in_process_vehicle()
    vehicle.commander.arm(True, 0)
    vehicle.commander.takeoff(None, vehicle.state, True, 0)
    now = 0
    for _ in range(2500):
        vehicle.step(now)
        vehicle.drain_outbox()
        now += 2000
    steps = int(seconds * 500)
    started = time.perf_counter()
    for _ in range(steps):
        vehicle.step(now)
        vehicle.drain_outbox()
        now += 2000
    return (time.perf_counter() - started) / steps * 1e6


def command(mav, system_id: int, command_id: int, *params: float) -> int:
    mav.mav.command_long_send(system_id, 1, command_id, 0, *(list(params) + [NAN] * (7 - len(params))))
    while (ack := mav.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)) is not None:
        if ack.command == command_id:
            return ack.result
    raise SystemExit(f"no COMMAND_ACK for {command_id}")


def measure_loop(instance: int, map_path: Path, speedup: float, wall_seconds: float) -> tuple[float, str]:
    """The loop rate while hovering (flight control running) with a second client on the GCS link."""
    proc = start(instance, map_path, speedup)
    mav = api_client(instance)
    drain = Drain(instance)
    drain.start()
    try:
        if command(mav, instance + 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) or command(
            mav, instance + 1, M.MAV_CMD_NAV_TAKEOFF
        ):
            raise SystemExit("arming or takeoff was refused")
        time.sleep(0.5)
        ratio = loop_rate(mav, wall_seconds, speedup)
    finally:
        drain.running = False
        drain.join(timeout=2)
        mav.close()
        summary = stop(proc)
    return ratio, summary


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--instance", type=int, default=19)
    p.add_argument("--map", type=Path, default=ROOT / "maps" / "open.txt")
    p.add_argument("--commands", type=int, default=300)
    args = p.parse_args()
    system_id = args.instance + 1

    proc = start(args.instance, args.map, 1)
    mav = api_client(args.instance)
    try:
        latencies = ack_latencies_ms(mav, system_id, args.commands)
        download_s, count = param_download_s(mav, system_id)
    finally:
        mav.close()
        stop(proc)
    proc = start(args.instance, args.map, 10)
    mav = api_client(args.instance)
    try:
        rates = stream_rates(mav, 30.0)
    finally:
        mav.close()
        stop(proc)
    loop = {speedup: measure_loop(args.instance, args.map, speedup, 6.0) for speedup in (1, 10, 20)}
    step_us = step_cost_us()
    mission_rows, mission_fields = bench_mission_link.results(args.instance, ROOT / "maps" / "forest.txt", 1, args.map)
    lossy_rows, lossy_fields = bench_lossy_link.results(args.instance, seed=1)

    latencies.sort()
    median_ms = statistics.median(latencies)
    p99_ms = latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))]
    errors = {
        M.mavlink_map[i].msgname: rates.get(M.mavlink_map[i].msgname, 0.0) / hz - 1.0
        for i, hz in ONBOARD_RATES_HZ.items() if i not in MODE_STREAMS  # a hovering vehicle sends none of those
    }
    worst_name = max(errors, key=lambda n: abs(errors[n]))

    rows = [
        ("COMMAND_ACK latency median, speed-up 1", f"{median_ms:.2f} ms", "<= 5 ms"),
        ("COMMAND_ACK latency p99, speed-up 1", f"{p99_ms:.2f} ms", ""),
        (f"parameter download ({count} params), speed-up 1", f"{download_s * 1e3:.1f} ms", "<= 1 s"),
        (
            f"worst stream rate error ({worst_name}), 30 s sim at x10",
            f"{errors[worst_name] * 100:+.2f} %",
            "within 5 %",
        ),
    ]
    rows += [
        (f"loop rate hovering at speed-up {s}, two clients", f"{ratio:.3f}", "1.00" if s <= 10 else "tests run here")
        for s, (ratio, _) in loop.items()
    ]
    rows.append(("vehicle step while hovering, in process", f"{step_us:.1f} us", "<= 100 us at x20"))
    rows += mission_rows + lossy_rows
    width = max(len(r[0]) for r in rows)
    print(f"{'measure':<{width}}  {'value':>12}  target")
    for name, value, target in rows:
        print(f"{name:<{width}}  {value:>12}  {target}")
    for name, error in sorted(errors.items()):
        print(f"  {name:<24} {rates.get(name, 0.0):8.2f} Hz  ({error * 100:+.2f} %)")
    for s, (_, summary) in loop.items():
        print(f"  speed-up {s}: {summary.splitlines()[-1] if summary else ''}")
    print(json.dumps({
        "ack_median_ms": round(median_ms, 3), "ack_p99_ms": round(p99_ms, 3),
        "param_download_s": round(download_s, 4), "param_count": count,
        "worst_stream_error": round(errors[worst_name], 4), "worst_stream": worst_name,
        "loop_rate": {str(s): round(r, 4) for s, (r, _) in loop.items()},
        "step_us": round(step_us, 1),
        "mission": mission_fields,
        "lossy": lossy_fields,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
