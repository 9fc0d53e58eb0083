"""The mission service wired into the real Vehicle (no sockets, simulated time): commands, broadcasts, RTL hand-over."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.component import MissionService
from autopilot.mission.geometry import MissionFrames
from autopilot.offboard import OffboardInput
from sim.mavlink import FlightMode, MavFrame
from sim.quadrotor import PHYSICS_DT_US
from tests.autopilot_process import in_process_vehicle, over_the_wire

pytestmark = pytest.mark.protocol

NAN = math.nan
SYSID = 1


class Wired:
    """in_process_vehicle with the mission and offboard components attached as main.py does."""

    def __init__(self) -> None:
        self.vehicle = v = in_process_vehicle(instance=0, spawn_ned_m=(0.0, 0.0, -0.25))
        frames = MissionFrames(v.origin, v.origin.ref_alt_m - v.commander.home.pos_ned_m[2])
        v.attach_mission(MissionService(frames, v.store, SYSID))
        v.attach_offboard(OffboardInput(SYSID, 1, frames, v.store))
        self.now_us = 0
        self.sent: list = []

    def send(self, msg) -> list:
        self.vehicle.handle(1, over_the_wire(msg), self.now_us)
        return self.drain()

    def drain(self) -> list:
        out = [m for _, m in self.vehicle.drain_outbox()]
        self.sent += out
        return out

    def run(self, seconds: float) -> None:
        for _ in range(int(seconds * 1e6 / PHYSICS_DT_US)):
            self.vehicle.step(self.now_us)
            self.now_us += PHYSICS_DT_US
            self.drain()

    def command(self, cmd: int, *params: float):
        msg = mavlink.MAVLink_command_long_message(SYSID, 1, cmd, 0, *params, *[NAN] * (7 - len(params)))
        (ack,) = [m for m in self.send(msg) if m.get_type() == "COMMAND_ACK"]
        return ack.result

    def upload(self, items) -> None:
        replies = self.send(mavlink.MAVLink_mission_count_message(SYSID, 1, len(items), 0))
        for item in items:
            assert [m.seq for m in replies if m.get_type() == "MISSION_REQUEST_INT"] == [item.seq]
            replies = self.send(item)
        assert [m.type for m in replies if m.get_type() == "MISSION_ACK"] == [mavlink.MAV_MISSION_ACCEPTED]


def local(seq, command, n=0.0, e=0.0, d=-2.0):
    return mavlink.MAVLink_mission_item_int_message(SYSID, 1, seq, MavFrame.LOCAL_NED, command, int(seq == 0), 1,
                                                    NAN, 0.5, 0.0, NAN, round(n * 1e4), round(e * 1e4), d, 0)


def test_mission_commands_broadcasts_and_the_rtl_hand_over():
    w = Wired()
    assert w.command(mavlink.MAV_CMD_MISSION_START, 0.0, 0.0) == mavlink.MAV_RESULT_DENIED  # no mission yet
    rtl = mavlink.MAVLink_mission_item_int_message(
        SYSID, 1, 3, MavFrame.MISSION, 20, 0, 1, NAN, NAN, NAN, NAN, 0, 0, NAN, 0
    )
    w.upload([local(0, 22), local(1, 16, n=3.0), local(2, 16, n=3.0, e=3.0), rtl])
    assert w.command(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 9.0) == mavlink.MAV_RESULT_DENIED
    assert w.command(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 1.0) == mavlink.MAV_RESULT_ACCEPTED
    w.run(0.1)
    assert [m.seq for m in w.sent if m.get_type() == "MISSION_CURRENT"][-1] == 1
    assert w.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == mavlink.MAV_RESULT_ACCEPTED
    assert w.command(mavlink.MAV_CMD_MISSION_START, 0.0, 0.0) == mavlink.MAV_RESULT_ACCEPTED
    assert w.vehicle.commander.mode is FlightMode.MISSION
    w.run(25.0)
    reached = [m.seq for m in w.sent if m.get_type() == "MISSION_ITEM_REACHED"]
    assert list(dict.fromkeys(reached)) == [0, 1, 2, 3]
    texts = [m.text for m in w.sent if m.get_type() == "STATUSTEXT"]
    assert any(text.startswith("RTL:") for text in texts) and not any("Failsafe" in text for text in texts)
    states = [m.mission_state for m in w.sent if m.get_type() == "MISSION_CURRENT"]
    assert states[-1] == 5 and 3 in states
