"""The real autopilot over real UDP at speedup 20: every stream's rate, SET/GET_MESSAGE_INTERVAL, REQUEST_MESSAGE."""

import socket
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.telemetry.streams import MODE_STREAMS, ONBOARD_RATES_HZ
from sim.mavlink.datagram import parse_datagram
from tests.autopilot_process import mavlink_client, running_autopilot, send_command
from tests.conftest import SHIPPED_MAPS_DIR

M = mavlink
INSTANCE = 11
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
START = (5.0, 5.0, 1.5)
WINDOW_SIM_S = 30.0


OUT_PORT = 24511

pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE, ports=(OUT_PORT,))]


@pytest.fixture(scope="module")
def out_listener():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", OUT_PORT))
    sock.settimeout(0.5)
    yield sock
    sock.close()


@pytest.fixture(scope="module")
def autopilot(out_listener):
    with running_autopilot(
        INSTANCE, OPEN_MAP, START, speedup=20, extra_args=["--out", f"udp:127.0.0.1:{OUT_PORT}"]
    ) as ap:
        yield ap


@pytest.fixture(scope="module")
def mav(autopilot):
    connection = mavlink_client(autopilot)
    assert connection.wait_heartbeat(timeout=5) is not None
    yield connection
    connection.close()


def sim_time_s(msg):
    if hasattr(msg, "time_boot_ms"):
        return msg.time_boot_ms / 1e3
    if hasattr(msg, "time_usec"):
        return msg.time_usec / 1e6
    return None


def collect(mav, sim_seconds, wall_timeout_s=20.0):
    """{msg type: [sim arrival times]}; arrival time is the newest timestamp seen in any message."""
    arrivals: dict[str, list[float]] = {}
    clock = None
    start = None
    deadline = time.monotonic() + wall_timeout_s
    while time.monotonic() < deadline:
        msg = mav.recv_match(blocking=True, timeout=0.5)
        if msg is None or msg.get_srcSystem() != INSTANCE + 1:
            continue
        stamp = sim_time_s(msg)
        if stamp is not None and msg.get_type() in ("ATTITUDE", "HIGHRES_IMU"):
            clock = stamp
        if clock is None:
            continue
        start = clock if start is None else start
        if clock - start >= sim_seconds:
            return arrivals
        arrivals.setdefault(msg.get_type(), []).append(clock if stamp is None else stamp)
    raise AssertionError(f"did not see {sim_seconds} s of simulated telemetry within {wall_timeout_s} s")


def rate_hz(times):
    return (len(times) - 1) / (times[-1] - times[0])


def command(mav, command_id, *params):
    return send_command(mav, INSTANCE + 1, command_id, *params)


def result(mav, command_id, *params):
    return command(mav, command_id, *params)[0].result


def test_every_api_link_stream_is_within_five_percent_of_its_rate(mav):
    arrivals = collect(mav, WINDOW_SIM_S)
    for msg_id, expected_hz in ONBOARD_RATES_HZ.items():
        name = M.mavlink_map[msg_id].msgname
        if msg_id in MODE_STREAMS:
            assert name not in arrivals, f"{name} while not orbiting"
            continue
        assert name in arrivals, f"{name} never arrived"
        assert rate_hz(arrivals[name]) == pytest.approx(expected_hz, rel=0.05), name


def test_set_message_interval_changes_the_rate_and_get_reports_it(mav):
    assert result(mav, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HIGHRES_IMU, 40_000) == M.MAV_RESULT_ACCEPTED
    ack, seen = command(mav, M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HIGHRES_IMU)
    (interval,) = [m for m in seen if m.get_type() == "MESSAGE_INTERVAL"]
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert (interval.message_id, interval.interval_us) == (M.MAVLINK_MSG_ID_HIGHRES_IMU, 40_000)
    arrivals = collect(mav, 10.0)
    assert rate_hz(arrivals["HIGHRES_IMU"]) == pytest.approx(25.0, rel=0.05)
    assert result(mav, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HIGHRES_IMU, 0) == M.MAV_RESULT_ACCEPTED
    assert result(mav, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HEARTBEAT, 100_000) == M.MAV_RESULT_FAILED


def test_request_message_answers_autopilot_version_and_denies_unknown_ids(mav):
    ack, seen = command(mav, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == M.MAV_RESULT_ACCEPTED and (ack.target_system, ack.target_component) == (245, 190)
    (version,) = [m for m in seen if m.get_type() == "AUTOPILOT_VERSION"]
    assert version.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_INT and version.get_srcComponent() == 1
    assert result(mav, M.MAV_CMD_REQUEST_MESSAGE, 300) == M.MAV_RESULT_DENIED


def test_an_out_target_receives_the_gcs_streams(autopilot, out_listener):
    kinds = set()
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and not {"HEARTBEAT", "ATTITUDE", "SYS_STATUS"} <= kinds:
        try:
            messages, _ = parse_datagram(out_listener.recv(65535))
        except TimeoutError:
            continue
        kinds.update(m.get_type() for m in messages if m.get_srcSystem() == autopilot.system_id)
    assert {"HEARTBEAT", "ATTITUDE", "SYS_STATUS"} <= kinds
