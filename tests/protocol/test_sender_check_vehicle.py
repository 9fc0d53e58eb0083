"""Scenario 23 on the real Vehicle (no sockets, simulated time): with MAV_GCS_SYSID set, another system
cannot command, write parameters, upload missions or keep the data-link failsafe quiet; no hidden
command (flight termination) works from it."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.component import MissionService
from autopilot.mission.geometry import MissionFrames
from sim.mavlink import MavCmd, MavMissionResult, MavResult
from sim.quadrotor import PHYSICS_DT_US
from tests.autopilot_process import in_process_vehicle, over_the_wire

pytestmark = pytest.mark.protocol

NAN = math.nan
GCS, INTRUDER = 255, 77


class Vehicle:
    def __init__(self, gcs_sysid: int) -> None:
        self.v = in_process_vehicle(instance=0, spawn_ned_m=(0.0, 0.0, -0.25))
        frames = MissionFrames(self.v.origin, self.v.origin.ref_alt_m - self.v.commander.home.pos_ned_m[2])
        self.v.attach_mission(MissionService(frames, self.v.store, 1))
        self.v.store.set("MAV_GCS_SYSID", gcs_sysid)
        self.now_us = 0

    def send(self, msg, sysid: int) -> list:
        self.v.handle(1, over_the_wire(msg, sysid, 190), self.now_us)
        return [m for _, m in self.v.drain_outbox()]

    def command(self, sysid: int, cmd: int, *params: float) -> list:
        msg = mavlink.MAVLink_command_long_message(1, 1, cmd, 0, *params, *[NAN] * (7 - len(params)))
        return [m.result for m in self.send(msg, sysid) if m.get_type() == "COMMAND_ACK"]

    def run(self, seconds: float, heartbeat_from: int | None = None) -> None:
        for step in range(int(seconds * 1e6 / PHYSICS_DT_US)):
            if heartbeat_from is not None and step % 500 == 0:
                self.send(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3), heartbeat_from)
            self.v.step(self.now_us)
            self.now_us += PHYSICS_DT_US
            self.v.drain_outbox()


def test_another_system_changes_nothing() -> None:
    vehicle = Vehicle(GCS)
    assert vehicle.command(INTRUDER, MavCmd.COMPONENT_ARM_DISARM, 1) == []
    assert not vehicle.v.commander.armed
    before = vehicle.v.store.get("MPC_XY_CRUISE")
    replies = vehicle.send(mavlink.MAVLink_param_set_message(1, 1, b"MPC_XY_CRUISE", 1.0, 9), INTRUDER)
    assert replies == [] and vehicle.v.store.get("MPC_XY_CRUISE") == before
    replies = vehicle.send(mavlink.MAVLink_mission_count_message(1, 1, 3, 0), INTRUDER)
    assert [m.type for m in replies if m.get_type() == "MISSION_ACK"] == [MavMissionResult.DENIED]
    assert vehicle.v.senders.refused == 3
    assert vehicle.command(GCS, MavCmd.COMPONENT_ARM_DISARM, 1) == [MavResult.ACCEPTED]
    assert vehicle.command(INTRUDER, MavCmd.DO_FLIGHTTERMINATION, 1) == []  # no hidden command, armed or not
    assert vehicle.v.commander.armed


def test_any_sender_by_default() -> None:
    vehicle = Vehicle(0)
    assert vehicle.command(INTRUDER, MavCmd.COMPONENT_ARM_DISARM, 1) == [MavResult.ACCEPTED]


def test_spoofed_heartbeats_do_not_feed_the_link_loss_timer() -> None:
    vehicle = Vehicle(GCS)
    vehicle.v.store.set("NAV_DLL_ACT", 1)
    vehicle.v.store.set("COM_DL_LOSS_T", 5.0)
    vehicle.run(0.1, heartbeat_from=GCS)
    assert vehicle.command(GCS, MavCmd.COMPONENT_ARM_DISARM, 1) == [MavResult.ACCEPTED]
    assert vehicle.command(GCS, MavCmd.NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, NAN) == [MavResult.ACCEPTED]
    vehicle.run(4.0, heartbeat_from=GCS)
    assert not vehicle.v.commander.link_lost
    vehicle.run(6.0, heartbeat_from=INTRUDER)
    assert vehicle.v.commander.link_lost
