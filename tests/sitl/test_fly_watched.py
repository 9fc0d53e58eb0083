"""A third-party pymavlink client watches the autopilot's telemetry on the GCS link while treehop-gcs flies it."""

import subprocess
import time

import pytest
from pymavlink import mavutil

from sim.mavlink import px4_ports
from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv

INSTANCE = 55
GCS_LINK_PORT = px4_ports(INSTANCE).gcs_bind
WATCH_TIMEOUT_S = 180

pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]


def test_a_pymavlink_client_sees_the_flight_from_its_own_port(tmp_path) -> None:
    argv = fly_argv(SHIPPED_MAPS_DIR / "forest.txt", tmp_path, INSTANCE, speedup=20)
    flight = subprocess.Popen(argv, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              env=FLIGHT_ENV)
    watcher = mavutil.mavlink_connection(f"udpout:127.0.0.1:{GCS_LINK_PORT}", source_system=201, source_component=190)
    highest_m, armed_seen, modes, last_heartbeat_s = 0.0, False, set(), 0.0
    deadline_s = time.monotonic() + WATCH_TIMEOUT_S
    try:
        while flight.poll() is None and time.monotonic() < deadline_s:
            if time.monotonic() - last_heartbeat_s > 0.5:
                try:
                    watcher.mav.heartbeat_send(
                        mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0
                    )
                except ConnectionRefusedError:
                    pass  # the autopilot is not up yet
                last_heartbeat_s = time.monotonic()
            try:
                msg = watcher.recv_match(type=["HEARTBEAT", "LOCAL_POSITION_NED"], blocking=True, timeout=0.2)
            except ConnectionRefusedError:
                continue
            if msg is None or msg.get_srcSystem() != INSTANCE + 1:
                continue
            if msg.get_type() == "HEARTBEAT":
                armed_seen |= bool(msg.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                modes.add(msg.custom_mode)
            else:
                highest_m = max(highest_m, -msg.z)
        output = flight.communicate(timeout=WATCH_TIMEOUT_S)[0]
    finally:
        if flight.poll() is None:
            flight.kill()
        watcher.close()
    assert flight.returncode == 0, output[-3000:]
    assert armed_seen and highest_m > 1.0
    assert (4 << 16) | (4 << 24) in modes, "the watcher never saw AUTO.MISSION in the heartbeat"
