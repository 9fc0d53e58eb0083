"""Bad input on the wire never stops the loop and is counted; user mistakes exit 2 with one line."""

import os
import socket
import subprocess

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import px4_ports
from tests.autopilot_process import autopilot_command, mavlink_client, running_autopilot, send_command
from tests.conftest import SHIPPED_MAPS_DIR

pytestmark = pytest.mark.sitl

M = mavlink
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
START = (5.0, 5.0, 1.5)


def garbage_datagrams():
    encoder = M.MAVLink(None, srcSystem=245, srcComponent=190)
    frame = M.MAVLink_command_long_message(13, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0).pack(encoder)
    wrong_crc = frame[:-1] + bytes([frame[-1] ^ 0x5A])
    oversized_length = b"\xfd\xff" + frame[2:]
    randoms = [os.urandom(n) for n in (1, 7, 64, 280, 1400)]
    return [frame[:12], frame[:-3], wrong_crc, oversized_length, *randoms]


@pytest.mark.instances(13)
def test_garbage_datagrams_are_counted_and_the_next_command_is_answered():
    with running_autopilot(13, OPEN_MAP, START, speedup=20) as ap:
        mav = mavlink_client(ap)
        mav.wait_heartbeat(timeout=5)
        sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        bad = garbage_datagrams()
        for datagram in bad:
            sender.sendto(datagram, ("127.0.0.1", ap.api_port))
        ack, _ = send_command(mav, ap.system_id, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        status = None
        for _ in range(20):
            status = mav.recv_match(type="SYS_STATUS", blocking=True, timeout=2)
            if status is not None and status.errors_comm >= len(bad):
                break
        assert status is not None and status.errors_comm == len(bad)
        sender.close()
        mav.close()


def run_to_exit(instance, args, timeout_s=20):
    return subprocess.run(autopilot_command(instance, None, None, 20, extra_args=args), capture_output=True, text=True,
                          timeout=timeout_s, env={**os.environ, "CI": "true"})


@pytest.mark.instances(14)
def test_a_port_in_use_is_one_line_and_exit_status_2():
    blocker = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    blocker.bind(("0.0.0.0", px4_ports(14).api_bind))
    try:
        done = subprocess.run(autopilot_command(14, OPEN_MAP, START, 20), capture_output=True, text=True, timeout=20)
    finally:
        blocker.close()
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert f"UDP port {px4_ports(14).api_bind}" in line and "--instance" in line


@pytest.mark.parametrize("args, expected", [
    (["--start", "9,9,2"], "inside the obstacle"),
    (["--start", "5,5,1.5", "--vehicle", "no_such_vehicle"], "no_such_vehicle"),
    (["--home", "100,8,400"], "--home 100,8,400"),
    (["--origin", "100,8,400"], "--origin 100,8,400"),
])
@pytest.mark.instances(15)
def test_user_mistakes_are_one_line_and_exit_status_2(args, expected):
    done = run_to_exit(15, ["--map", str(OPEN_MAP), *args])
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert expected in line and "Traceback" not in done.stderr


@pytest.mark.instances(15)
def test_without_a_map_a_start_outside_the_default_world_is_one_line_and_exit_status_2():
    done = run_to_exit(15, ["--start", "700,0,1"])
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert "outside the map boundary [-600, -600, 0]-[600, 600, 120]" in line and "Traceback" not in done.stderr
