"""Benchmark the autopilot process as a user runs it: the achieved speed-up at a high requested one.

    .venv/bin/python tools/bench_process.py [--seconds 20] [--speedup 1000] [--instance 98] [--map maps/forest.txt]

For each vehicle preset (tello, x500), with and without a run folder (flight.tlog and
autopilot.rrd), it starts the real `treehop-autopilot` at `--speedup`, reads both links with a
client (the GCS link's 14550 and the API link's 14540+I, one heartbeat a second to each so the
vehicle knows someone listens), and measures over `--seconds` of wall time:
- the achieved speed-up (simulated seconds, from the vehicle's own time_boot_ms, per wall second);
- wall microseconds per simulated second, and that figure split by part (physics, control, sensors
  and estimator, commander and navigator (the rest of the vehicle's loop), telemetry build, packing,
  sending, tlog, rrd, receiving, other) from a
  second run of the same case under cProfile. The profiler slows everything, so the split is the
  profiled run's shares applied to the unprofiled figure;
- messages per second on each link;
- the time to the first heartbeat: wall seconds from starting the process to its first HEARTBEAT on a link
  (imports, the map, the state folder and, with a run folder, Rerun's start-up), unprofiled runs only.
Target (issue: speed): >= 100x with tlog and rrd on (<= 10 ms of wall time per simulated second).

Run it alone on the machine: other load lowers every figure. Prints a table, then one JSON line.
"""

import os

os.environ["MAVLINK20"] = "1"

import argparse
import json
import pstats
import select
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sim.mavlink import px4_ports  # noqa: E402

LOCALHOST = "127.0.0.1"
CLIENT_SYSID, CLIENT_COMPID = 255, 190
HEARTBEAT_PERIOD_S = 1.0
TARGET_SPEEDUP = 100.0
PRESETS = ("tello", "x500")
STARTUP_TIMEOUT_S = 20.0
COMMAND_TIMEOUT_S = 0.5
COMMAND_TRIES = 5

# Where a profiled function's own time goes: the first fragment of its file path that matches.
PARTS: tuple[tuple[str, str], ...] = (
    ("sim/quadrotor/", "physics"),
    ("autopilot/control/", "control"),
    ("autopilot/flight_control", "control"),
    ("autopilot/telemetry/", "telemetry build"),
    ("autopilot/tlog", "tlog"),
    ("autopilot/rerun_log", "rrd"),
    ("autopilot/estimator/", "sensors and estimator"),
    ("autopilot/state_estimation", "sensors and estimator"),
    ("sim/sensors/", "sensors and estimator"),
    ("sim/noise", "sensors and estimator"),
    ("/rerun", "rrd"),
    ("/pyarrow/", "rrd"),
    ("pymavlink/", "packing"),
    ("autopilot/link", "sending"),
    ("autopilot/", "commander and navigator"),
    ("sim/", "physics"),
)
PART_NAMES = ("physics", "control", "sensors and estimator", "commander and navigator", "telemetry build", "packing",
              "sending", "receiving", "tlog", "rrd", "other")


# The profiler starts after the imports, so the split measures the loop, not the start-up.
PROFILED_MAIN = """
import os, sys
os.environ["MAVLINK20"] = "1"
import cProfile
import autopilot.main, autopilot.rerun_log
out = sys.argv.pop(1)
profiler = cProfile.Profile()
profiler.enable()
code = autopilot.main.main(sys.argv[1:])
profiler.disable()
profiler.dump_stats(out)
sys.exit(code)
"""


@dataclass
class LinkCounter:
    """One client socket: messages counted, the vehicle's latest and first boot time seen."""

    name: str
    sock: socket.socket
    remote: tuple[str, int]
    messages: int = 0
    heartbeats: int = 0
    accepted: set[int] = field(default_factory=set)
    parser: mavlink.MAVLink = field(default_factory=lambda: mavlink.MAVLink(None, CLIENT_SYSID, CLIENT_COMPID))


def part_of(filename: str, funcname: str, caller_part: str | None) -> str:
    """The part a function's own time belongs to; C functions (file '~') belong to their caller's part."""
    path = filename.replace("\\", "/")
    if path.startswith("<frozen"):
        return "start-up"
    if path == "~":
        if "sendto" in funcname:
            return "sending"
        if "recvfrom" in funcname or "select" in funcname:
            return "receiving"
        return caller_part or "other"
    for fragment, part in PARTS:
        if fragment in path:
            return part
    return "other"


def profile_split(profile_path: Path) -> dict[str, float]:
    """Shares of the profiled process's time by part (sleeping in select excluded)."""
    stats = pstats.Stats(str(profile_path)).stats  # type: ignore[attr-defined]
    totals = dict.fromkeys((*PART_NAMES, "start-up"), 0.0)
    for (filename, _line, funcname), (_cc, _nc, tottime, _ct, callers) in stats.items():
        if filename == "~" and callers:
            for (cfile, _cline, cfunc), edge in callers.items():
                totals[part_of(filename, funcname, part_of(cfile, cfunc, None))] += edge[2]
        else:
            totals[part_of(filename, funcname, None)] += tottime
    totals.pop("start-up", None)  # lazy imports inside the run (rerun's, on the first record)
    busy = sum(totals.values()) or 1.0
    return {part: value / busy for part, value in totals.items()}


def start_autopilot(args: argparse.Namespace, preset: str, run_dir: Path | None, profile: Path | None,
                    log_path: Path) -> subprocess.Popen:
    cmd = [sys.executable] + (["-c", PROFILED_MAIN, str(profile)] if profile is not None else ["-m", "autopilot"])
    cmd += ["--map", str(args.map), "--instance", str(args.instance),
            "--speedup", f"{args.speedup:g}", "--vehicle", preset]
    if run_dir is not None:
        cmd += ["--run-dir", str(run_dir)]
    with log_path.open("wb") as log:
        return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=log)


def measure(args: argparse.Namespace, preset: str, logging: bool, profile: bool) -> dict:
    """One run of one case; returns the client's counts (and the profile split when profiled)."""
    with tempfile.TemporaryDirectory(prefix="treehop-bench-process-") as tmp:
        tmp_path = Path(tmp)
        ports = px4_ports(args.instance)
        links = [LinkCounter("gcs", _bind(ports.gcs_remote), (LOCALHOST, ports.gcs_bind)),
                 LinkCounter("api", _bind(ports.api_remote), (LOCALHOST, ports.api_bind))]
        profile_path = tmp_path / "autopilot.prof" if profile else None
        started = time.perf_counter()
        proc = start_autopilot(args, preset, tmp_path / "run" if logging else None, profile_path, tmp_path / "ap.log")
        try:
            _first_heartbeat(links, proc, tmp_path / "ap.log")
            first_heartbeat_s = time.perf_counter() - started
            _take_off(links, args.instance + 1)
            first = _read(links, 0.1)
            began = time.perf_counter()
            last_beat = 0.0
            boot_ms = first
            for link in links:
                link.messages = 0
            while (now := time.perf_counter()) - began < args.seconds:
                if now - last_beat >= HEARTBEAT_PERIOD_S:
                    last_beat = now
                    _heartbeat(links)
                boot_ms = max(boot_ms, _read(links, 0.05))
            wall_s = time.perf_counter() - began
        finally:
            proc.send_signal(signal.SIGTERM)
            proc.wait(timeout=60)
            for link in links:
                link.sock.close()
        sim_s = (boot_ms - first) / 1000.0
        result = {"preset": preset, "logging": logging, "wall_s": wall_s, "sim_s": sim_s,
                  "speedup": sim_s / wall_s, "msgs_per_s": {link.name: link.messages / wall_s for link in links},
                  "first_heartbeat_s": first_heartbeat_s}
        if profile_path is not None:
            result["split"] = profile_split(profile_path)
        return result


def _bind(port: int) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    sock.bind((LOCALHOST, port))
    sock.setblocking(False)
    return sock


def _read(links: list[LinkCounter], timeout_s: float) -> int:
    """Drain what arrived; the newest time_boot_ms seen (0 if none)."""
    newest = 0
    ready = select.select([link.sock for link in links], [], [], timeout_s)[0]
    for link in links:
        if link.sock not in ready:
            continue
        while True:
            try:
                data = link.sock.recv(65535)
            except BlockingIOError:
                break
            for msg in link.parser.parse_buffer(data) or ():
                link.messages += 1
                if msg.get_type() == "COMMAND_ACK" and msg.result == mavlink.MAV_RESULT_ACCEPTED:
                    link.accepted.add(msg.command)
                link.heartbeats += msg.get_type() == "HEARTBEAT"
                boot_ms = getattr(msg, "time_boot_ms", None)
                if isinstance(boot_ms, int):
                    newest = max(newest, boot_ms)
    return newest


def _heartbeat(links: list[LinkCounter]) -> None:
    for link in links:
        msg = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                                mavlink.MAV_STATE_ACTIVE, 3)
        link.sock.sendto(msg.pack(link.parser), link.remote)


def _take_off(links: list[LinkCounter], system_id: int) -> None:
    """Arm and take off on the API link, so the cascade and the navigator run as they do in flight."""
    api = links[1]
    for command in (mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_CMD_NAV_TAKEOFF):
        first_param = 1.0 if command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM else float("nan")
        for confirmation in range(COMMAND_TRIES):
            msg = mavlink.MAVLink_command_long_message(system_id, 1, command, confirmation, first_param,
                                                       *[float("nan")] * 6)
            api.sock.sendto(msg.pack(api.parser), api.remote)
            deadline = time.perf_counter() + COMMAND_TIMEOUT_S
            while command not in api.accepted and time.perf_counter() < deadline:
                _read(links, COMMAND_TIMEOUT_S)
            if command in api.accepted:
                break
        else:
            raise SystemExit(f"bench_process: command {command} was not accepted")


def _first_heartbeat(links: list[LinkCounter], proc: subprocess.Popen, log_path: Path) -> None:
    deadline = time.perf_counter() + STARTUP_TIMEOUT_S
    while time.perf_counter() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"bench_process: the autopilot exited: {log_path.read_text(errors='replace').strip()}")
        _read(links, 0.01)
        if any(link.heartbeats for link in links):
            return
    raise SystemExit(f"bench_process: no heartbeat within {STARTUP_TIMEOUT_S:g} s")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    p.add_argument("--seconds", type=float, default=20.0, help="wall seconds measured per case")
    p.add_argument("--speedup", type=float, default=1000.0, help="the autopilot's requested speed-up")
    p.add_argument("--instance", type=int, default=98)
    p.add_argument("--map", type=Path, default=ROOT / "maps" / "forest.txt")
    p.add_argument("--no-profile", action="store_true", help="skip the profiled runs (no split by part)")
    args = p.parse_args()
    rows = []
    for preset in PRESETS:
        for logging in (False, True):
            row = measure(args, preset, logging, profile=False)
            if not args.no_profile:
                row["split"] = measure(args, preset, logging, profile=True)["split"]
            rows.append(row)
    _print_table(rows)
    logged = [row["speedup"] for row in rows if row["logging"]]
    print(json.dumps({"benchmark": "process", "requested_speedup": args.speedup, "seconds": args.seconds,
                      "cases": rows, "target_speedup": TARGET_SPEEDUP,
                      "target_met": bool(logged) and min(logged) >= TARGET_SPEEDUP}))
    return 0


def _print_table(rows: list[dict]) -> None:
    parts = [part for part in PART_NAMES if any(row.get("split", {}).get(part, 0.0) > 0.0 for row in rows)]
    head = (f"{'preset':8} {'run dir':7} {'speedup':>8} {'us/sim s':>9} {'gcs msg/s':>9} {'api msg/s':>9} "
            f"{'1st hb s':>8}")
    print(head + "".join(f" {part[:12]:>12}" for part in parts))
    print("-" * (len(head) + 13 * len(parts)))
    for row in rows:
        us_per_sim_s = 1e6 / row["speedup"] if row["speedup"] > 0 else float("inf")
        line = (f"{row['preset']:8} {'yes' if row['logging'] else 'no':7} {row['speedup']:8.1f} {us_per_sim_s:9.0f} "
                f"{row['msgs_per_s']['gcs']:9.0f} {row['msgs_per_s']['api']:9.0f} {row['first_heartbeat_s']:8.2f}")
        split = row.get("split", {})
        print(line + "".join(f" {split.get(part, 0.0) * us_per_sim_s:12.0f}" for part in parts))
    print("split columns: wall us per simulated second in each part (profiled shares of the unprofiled figure)")


if __name__ == "__main__":
    sys.exit(main())
