"""The right vehicle or a clear refusal, with several autopilots on one machine (real processes, real UDP)."""

import json
import subprocess
import sys

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink.ports import GCS_REMOTE_PORT
from tests.autopilot_process import mavlink_client, running_autopilot
from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv
from tests.udp_ports import claim_port

FOREST = SHIPPED_MAPS_DIR / "forest.txt"
FOREST_START_ENU_M = (2.0, 8.0, 1.5)
CLASH_INSTANCE = 75
NEIGHBOURS = (76, 77)
ABSENT_INSTANCE = 79
TIMEOUT_S = 240
NEIGHBOUR_SPEEDUP = 5.0
"""The neighbours mostly wait on the ground station's wall-clock heartbeat timeout (15 s) and start-up;
at 5x they keep a tenth of a core each instead of most of one, and the flown one still lands in seconds."""

pytestmark = [pytest.mark.sitl,
              pytest.mark.instances(CLASH_INSTANCE, *NEIGHBOURS, ABSENT_INSTANCE, ports=(GCS_REMOTE_PORT,))]


def run_gcs(*args: str) -> subprocess.CompletedProcess:
    claim_port(GCS_REMOTE_PORT)  # a plain `fly` listens on 14550, as QGC does
    return subprocess.run([sys.executable, "-m", "gcs", *args], cwd=PROJECT_ROOT, capture_output=True, text=True,
                          timeout=TIMEOUT_S, env=FLIGHT_ENV)


def armed_heartbeats(tlog) -> int:
    log = mavutil.mavlink_connection(str(tlog), dialect="common")
    count = 0
    while (msg := log.recv_match(type="HEARTBEAT", blocking=False)) is not None:
        count += bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    return count


def test_a_spawned_autopilot_that_cannot_have_its_ports_is_reported_and_nothing_is_armed(tmp_path) -> None:
    with running_autopilot(CLASH_INSTANCE, FOREST, FOREST_START_ENU_M, speedup=NEIGHBOUR_SPEEDUP,
                           run_dir=tmp_path / "other") as other:
        result = subprocess.run(fly_argv(FOREST, tmp_path / "run", CLASH_INSTANCE), cwd=PROJECT_ROOT,
                                capture_output=True, text=True, timeout=TIMEOUT_S, env=FLIGHT_ENV)
        mav = mavlink_client(other)
        heartbeat = mav.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
        mav.close()
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.count("\n") == 1, result.stderr
    assert result.stderr.startswith("treehop-gcs fly: error: the spawned autopilot exited with status 2")
    assert f"UDP port {18570 + CLASH_INSTANCE} for the GCS link is not available" in result.stderr
    assert "waiting for the spawned autopilot" in result.stdout and "planned" not in result.stdout
    assert heartbeat is not None and not heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert armed_heartbeats(tmp_path / "other" / "flight.tlog") == 0


@pytest.fixture(scope="module")
def neighbours(tmp_path_factory):
    """Two autopilots on one machine, both sending to 14550, each with its own run folder."""
    root = tmp_path_factory.mktemp("neighbours")
    at = (FOREST, FOREST_START_ENU_M, NEIGHBOUR_SPEEDUP)
    with running_autopilot(NEIGHBOURS[0], *at, run_dir=root / "a") as first, \
            running_autopilot(NEIGHBOURS[1], *at, run_dir=root / "b") as second:
        yield root, first, second


def test_an_absent_vehicle_is_named_with_the_autopilots_that_were_heard(neighbours, tmp_path) -> None:
    result = run_gcs("fly", str(FOREST), "--instance", str(ABSENT_INSTANCE), "--run-dir", str(tmp_path))
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.count("\n") == 1, result.stderr
    line = result.stderr
    assert line.startswith(f"treehop-gcs fly: error: no heartbeat from system {ABSENT_INSTANCE + 1} on udpin:")
    assert "system 77 (--instance 76)" in line and "system 78 (--instance 77)" in line
    assert f"waiting for a heartbeat from system {ABSENT_INSTANCE + 1}" in result.stdout


def test_plain_fly_flies_only_its_instances_system(neighbours, tmp_path) -> None:
    root, first, second = neighbours
    result = run_gcs("fly", str(FOREST), "--instance", str(second.instance), "--seed", "1", "--run-dir", str(tmp_path))
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached_goal"] and not summary["interrupted"]
    log = mavutil.mavlink_connection(str(tmp_path / "flight.tlog"), dialect="common")
    sources = set()
    while (msg := log.recv_match(blocking=False)) is not None:
        sources.add(msg.get_srcSystem())
    assert sources == {second.system_id, 255}  # the vehicle and the ground station; never the neighbour
    assert armed_heartbeats(root / "a" / "flight.tlog") == 0
    waits = (f"a heartbeat from system {second.system_id}", "the vehicle's health, home position and local position")
    for wait in waits:
        assert result.stdout.count(f"waiting for {wait}") == 1
