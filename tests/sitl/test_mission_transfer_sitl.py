"""A pymavlink client uploads a 500-item mission to the real autopilot over UDP and downloads it identical."""

import math
import struct
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.geodesy import DEFAULT_HOME
from tests.autopilot_process import mavlink_client, running_autopilot
from tests.conftest import SHIPPED_MAPS_DIR

INSTANCE = 20
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
START = (5.0, 5.0, 1.5)
COUNT = 500
LAT0, LON0 = round(DEFAULT_HOME[0] * 1e7), round(DEFAULT_HOME[1] * 1e7)

pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]


def items(target: tuple[int, int]) -> list[mavlink.MAVLink_mission_item_int_message]:
    """Waypoints 0.01 deg*1e-3 apart inside the open map, each speed-tagged; params exercise float32 bits."""
    out = []
    for seq in range(COUNT):
        if seq % 2:
            out.append(mavlink.MAVLink_mission_item_int_message(
                *target, seq, 2, 178, 0, 1, 1.0, 0.5 + seq / 997.0, -1.0, 0.0, 0, 0, math.nan, 0))
        else:
            out.append(mavlink.MAVLink_mission_item_int_message(
                *target, seq, 6, 16, int(seq == 0), 1, 0.0, 0.25 + seq / 4001.0, 0.0, math.nan,
                LAT0 + 900 + seq * 3, LON0 + 900 + seq * 5, 1.0 + seq / 1000.0, 0))
    return out


def fields(msg) -> tuple:
    floats = struct.pack("<5f", msg.param1, msg.param2, msg.param3, msg.param4, msg.z)
    return (msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue, msg.x, msg.y, floats, msg.mission_type)


def receive(mav, kinds: set[str], deadline: float):
    while time.monotonic() < deadline:
        msg = mav.recv_match(type=list(kinds), blocking=True, timeout=0.5)
        if msg is not None and msg.get_srcSystem() == INSTANCE + 1:
            return msg
    raise AssertionError(f"no {kinds} before the deadline")


def test_a_500_item_mission_uploads_and_downloads_identical(tmp_path):
    with running_autopilot(INSTANCE, OPEN_MAP, START, speedup=10) as ap:
        mav = mavlink_client(ap)
        assert mav.wait_heartbeat(timeout=5) is not None
        target = (ap.system_id, 1)
        sent = items(target)
        deadline = time.monotonic() + 60.0
        mav.mav.send(mavlink.MAVLink_mission_count_message(*target, COUNT, 0))
        requested = []
        while True:
            msg = receive(mav, {"MISSION_REQUEST_INT", "MISSION_ACK"}, deadline)
            if msg.get_type() == "MISSION_ACK":
                break
            requested.append(msg.seq)
            mav.mav.send(sent[msg.seq])
        assert msg.type == mavlink.MAV_MISSION_ACCEPTED
        assert sorted(set(requested)) == list(range(COUNT))

        mav.mav.send(mavlink.MAVLink_mission_request_list_message(*target, 0))
        count = receive(mav, {"MISSION_COUNT"}, deadline)
        assert count.count == COUNT
        got = []
        while len(got) < COUNT:
            mav.mav.send(mavlink.MAVLink_mission_request_int_message(*target, len(got), 0))
            item = receive(mav, {"MISSION_ITEM_INT"}, deadline)
            if item.seq == len(got):
                got.append(item)
        mav.mav.send(mavlink.MAVLink_mission_ack_message(*target, mavlink.MAV_MISSION_ACCEPTED, 0))
        assert [fields(m) for m in got] == [fields(m) for m in sent]
        mav.close()
