"""Flights whose autopilot process stalls (stopped by SIGSTOP, as a busy machine's scheduler stops it).

Offboard: each setpoint is the trajectory at the vehicle's time as the ground station extrapolates it from
the last telemetry stamp. While the autopilot is stopped no stamps come, and a stream extrapolating far
wakes the vehicle to a setpoint far down the path: with a 0.5 s cap, 1 m at 2 m/s, which in CI's forest
flight cut a corner into a tree. The check is on the vehicle's time as flight.tlog carries it: no setpoint
leads the newest stamp heard before it by more than the cap.

Mission: stopped for longer than HEARTBEAT_LOSS_S, the vehicle falls silent as a lost link would, but comes
back with its clock barely moved: the ground station says so and flies on, where it used to fail the flight.
"""

import json
import os
import pathlib
import signal
import subprocess
import time

import pytest
from pymavlink import mavutil

from gcs.flight.flight_link import HEARTBEAT_LOSS_S
from gcs.flight.procedure import STREAM_MAX_AHEAD_US
from gcs.link.connection import GCS_SYSTEM_ID
from tests.conftest import PROJECT_ROOT
from tests.flight_process import FLIGHT_ENV, fly_argv

OFFBOARD_INSTANCE, MISSION_INSTANCE = 183, 184
pytestmark = pytest.mark.sitl

FOREST = PROJECT_ROOT / "maps" / "forest.txt"
OPEN_MAP = PROJECT_ROOT / "maps" / "open.txt"
SPEEDUP = 3
MISSION_SPEEDUP = 10
MISSION_STALL_WALL_S = HEARTBEAT_LOSS_S + 1.0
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


def fly_with_stalls(argv: list[str], from_line: str, stalls: int, stall_s: float) -> tuple[int, str]:
    """Run the flight, stopping its autopilot `stalls` times for `stall_s` of wall time once `from_line` printed
    (the sleeps inject the fault; every check is on the vehicle's time). (exit status, everything it printed)."""
    with subprocess.Popen(argv, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          env=FLIGHT_ENV) as flight:
        assert flight.stdout is not None
        lines = []
        for line in flight.stdout:
            lines.append(line)
            if line.startswith(from_line):
                break
        autopilot = autopilot_pid(flight.pid)
        for _ in range(stalls):
            os.kill(autopilot, signal.SIGSTOP)
            time.sleep(stall_s)
            os.kill(autopilot, signal.SIGCONT)
            time.sleep(BETWEEN_STALLS_WALL_S)
        output, _ = flight.communicate(timeout=TIMEOUT_S)
    return flight.returncode, "".join(lines) + output


@pytest.mark.instances(OFFBOARD_INSTANCE)
def test_a_stalled_autopilot_wakes_to_a_setpoint_at_most_the_cap_ahead(tmp_path: pathlib.Path) -> None:
    argv = fly_argv(FOREST, tmp_path, OFFBOARD_INSTANCE, "--seed", "1", mode="offboard", speedup=SPEEDUP)
    returncode, report = fly_with_stalls(argv, "offboard trajectory started", STALLS, STALL_WALL_S)
    assert returncode == 0, report[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached_goal"] and summary["collisions"] == 0, report[-3000:]
    assert summary["tracking_max_m"] < TRACKING_MAX_M, summary

    leads = setpoint_leads_ms(tmp_path / "flight.tlog", OFFBOARD_INSTANCE + 1)
    assert len(leads) > 500
    cap_ms = STREAM_MAX_AHEAD_US // 1000
    # The stalls did run the stream into its cap (0.4 s of wall time is 1.2 s of the vehicle's), and never past it.
    assert cap_ms / 2 < max(leads) <= cap_ms, sorted(leads)[-10:]


@pytest.mark.instances(MISSION_INSTANCE)
def test_an_autopilot_stalled_longer_than_the_heartbeat_timeout_is_not_a_lost_link(tmp_path: pathlib.Path) -> None:
    argv = fly_argv(OPEN_MAP, tmp_path, MISSION_INSTANCE, "--seed", "1", speedup=MISSION_SPEEDUP)
    returncode, report = fly_with_stalls(argv, "mission started", 1, MISSION_STALL_WALL_S)
    assert returncode == 0, report[-3000:]
    assert f"no heartbeat from system {MISSION_INSTANCE + 1} for 3 s: waiting for it" in report, report[-3000:]
    assert "(a stalled process, not a lost link): carrying on" in report, report[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached_goal"] and summary["failover"] is None, summary
