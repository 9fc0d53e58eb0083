"""An offboard flight whose autopilot process stalls: the stream must not run ahead of the stalled vehicle.

Each setpoint is the trajectory at the vehicle's time as the ground station extrapolates it from the last
telemetry stamp. While the autopilot's process is stopped (here by SIGSTOP, as a busy machine's scheduler
stops it) no stamps come, and a stream extrapolating far wakes the vehicle to a setpoint far down the path:
with a 0.5 s cap, 1 m at 2 m/s, which in CI's forest flight cut a corner into a tree. The check is on the
vehicle's time as flight.tlog carries it: no setpoint leads the newest stamp heard before it by more than
the cap.
"""

import json
import os
import pathlib
import signal
import subprocess
import time

import pytest
from pymavlink import mavutil

from gcs.flight.procedure import STREAM_MAX_AHEAD_US
from gcs.link.connection import GCS_SYSTEM_ID
from tests.conftest import PROJECT_ROOT
from tests.flight_process import FLIGHT_ENV, fly_argv

INSTANCE = 183
pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]

FOREST = PROJECT_ROOT / "maps" / "forest.txt"
SPEEDUP = 3
STALLS = 4
STALL_WALL_S = 0.4  # 1.2 s of the vehicle's time at 3x: longer than the cap, shorter than the gcs's link timeout
BETWEEN_STALLS_WALL_S = 1.0
TRACKING_MAX_M = 0.5
TIMEOUT_S = 240


def autopilot_pid(fly_pid: int) -> int:
    """The spawned autopilot: the flight process's one child."""
    children = pathlib.Path(f"/proc/{fly_pid}/task/{fly_pid}/children").read_text().split()
    assert len(children) == 1, children
    return int(children[0])


def setpoint_leads_ms(tlog: pathlib.Path, vehicle_sysid: int) -> list[int]:
    """For each setpoint the ground station sent, its time_boot_ms less the newest vehicle stamp logged before it."""
    log = mavutil.mavlink_connection(str(tlog))
    newest_ms, leads = 0, []
    while (msg := log.recv_match()) is not None:
        source = msg.get_srcSystem()
        if source == vehicle_sysid and hasattr(msg, "time_boot_ms"):
            newest_ms = max(newest_ms, msg.time_boot_ms)
        elif source == GCS_SYSTEM_ID and msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
            leads.append(msg.time_boot_ms - newest_ms)
    return leads


def test_a_stalled_autopilot_wakes_to_a_setpoint_at_most_the_cap_ahead(tmp_path: pathlib.Path) -> None:
    argv = fly_argv(FOREST, tmp_path, INSTANCE, "--seed", "1", mode="offboard", speedup=SPEEDUP)
    with subprocess.Popen(argv, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          env=FLIGHT_ENV) as flight:
        assert flight.stdout is not None
        lines = []
        for line in flight.stdout:
            lines.append(line)
            if line.startswith("offboard trajectory started"):
                break
        autopilot = autopilot_pid(flight.pid)
        for _ in range(STALLS):
            os.kill(autopilot, signal.SIGSTOP)
            time.sleep(STALL_WALL_S)  # the fault injected, not a measurement: the checks are on the vehicle's time
            os.kill(autopilot, signal.SIGCONT)
            time.sleep(BETWEEN_STALLS_WALL_S)
        output, _ = flight.communicate(timeout=TIMEOUT_S)
    report = "".join(lines) + output
    assert flight.returncode == 0, report[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached_goal"] and summary["collisions"] == 0, report[-3000:]
    assert summary["tracking_max_m"] < TRACKING_MAX_M, summary

    leads = setpoint_leads_ms(tmp_path / "flight.tlog", INSTANCE + 1)
    assert len(leads) > 500
    cap_ms = STREAM_MAX_AHEAD_US // 1000
    # The stalls did run the stream into its cap (0.4 s of wall time is 1.2 s of the vehicle's), and never past it.
    assert cap_ms / 2 < max(leads) <= cap_ms, sorted(leads)[-10:]
