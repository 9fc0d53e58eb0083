"""Ctrl-C during a flight: the ground station lands the vehicle, disarms it, stops its autopilot and exits 130."""

import json
import signal
import subprocess
import time

import pytest
from pymavlink import mavutil

from sim.mavlink import px4_ports
from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv

INSTANCE = 56
INTO_THE_MISSION_MS = 2000
"""How far into the mission, in the vehicle's simulated time, the user presses Ctrl-C."""

pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]


def wait_until_simulated_ms_pass(elapsed_ms: int, timeout_s: float) -> None:
    """Watch the vehicle's own clock on the GCS link (LOCAL_POSITION_NED.time_boot_ms) until elapsed_ms pass.

    Simulated time, not a wall-clock sleep: on a busy machine the vehicle may run far slower than its
    speed-up, and the interrupt must still come a known way into the flight."""
    watcher = mavutil.mavlink_connection(f"udpout:127.0.0.1:{px4_ports(INSTANCE).gcs_bind}",
                                         source_system=201, source_component=190)
    deadline_s, start_ms, last_heartbeat_s = time.monotonic() + timeout_s, None, 0.0
    try:
        while time.monotonic() < deadline_s:
            if time.monotonic() - last_heartbeat_s > 0.5:  # the autopilot answers a peer it has heard from
                watcher.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID,
                                           0, 0, 0)
                last_heartbeat_s = time.monotonic()
            msg = watcher.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=0.2)
            if msg is None or msg.get_srcSystem() != INSTANCE + 1:
                continue
            start_ms = msg.time_boot_ms if start_ms is None else start_ms
            if msg.time_boot_ms - start_ms >= elapsed_ms:
                return
        raise AssertionError(f"the vehicle's clock did not advance {elapsed_ms} ms in {timeout_s} s")
    finally:
        watcher.close()


def test_ctrl_c_lands_and_disarms_before_exiting(tmp_path) -> None:
    # At real time the 17 s mission lasts 17 s of wall time, so a busy machine still has the watcher on the
    # vehicle's clock well before the landing (at 2x, on CI's busy cores, a whole mission once went by before
    # the watcher had seen 2 s of it); the interrupt's moment itself is measured in simulated time.
    argv = fly_argv(SHIPPED_MAPS_DIR / "window.txt", tmp_path, INSTANCE, speedup=1)
    flight = subprocess.Popen(argv, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              env=FLIGHT_ENV)
    lines = []
    deadline_s = time.monotonic() + 120
    try:
        while time.monotonic() < deadline_s and (line := flight.stdout.readline()):
            lines.append(line)
            if line.startswith("mission started"):
                wait_until_simulated_ms_pass(INTO_THE_MISSION_MS, timeout_s=60)
                flight.send_signal(signal.SIGINT)
                break
        output = "".join(lines) + flight.communicate(timeout=90)[0]
    finally:
        if flight.poll() is None:
            flight.kill()
    assert flight.returncode == 130, output[-3000:]
    assert "the vehicle landed and disarmed" in output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert not summary["reached_goal"] and summary["collisions"] == 0 and summary["interrupted"] is True
    # What was flown is measured, up to where the vehicle was when the ground station stopped listening.
    for figure in ("flight_time_s", "flown_length_m", "tracking_rms_m", "tracking_max_m", "final_distance_m",
                   "achieved_speedup"):
        assert summary[figure] is not None and 0 < summary[figure] < 1000, (figure, summary)
    assert "stopped at" in (tmp_path / "autopilot.log").read_text()
