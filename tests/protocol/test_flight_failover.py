"""The flight on a bad link, against a fake vehicle on a fake clock: an unanswered exchange asked again or
seen to take effect, the vehicle's time between its stamps, the ground station's heartbeat, and what the
ground station says (and summary.json keeps) when the vehicle fails over or the link is lost."""

import json

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs.flight.failover import Failover, FailoverWatch, VehicleFailoverError
from gcs.flight.gcs_heartbeat import GcsHeartbeat
from gcs.flight.link_loss import after_link_loss
from gcs.flight.recorder import FlightRecord
from gcs.flight.summary import FlightFacts, summarize
from gcs.flight.vehicle_clock import VehicleClock
from gcs.flight.vehicle_view import PositionSample
from sim.mavlink import FlightMode
from sim.world import World, parse_map
from tests.protocol.test_flight_link_clock import FakeVehicle, SilentVehicle, connected, wire

pytestmark = pytest.mark.protocol

ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM


class ModeVehicle(SilentVehicle):
    """SilentVehicle whose heartbeats carry `mode` and `armed`; its clock runs on through `silent_reads`."""

    def __init__(self, step_us: int, wall_step_s: float = 0.001) -> None:
        super().__init__(step_us, wall_step_s, clock_runs_while_silent=True)
        self.mode, self.armed = FlightMode.LOITER, False

    def beat(self) -> mavlink.MAVLink_message:
        base = mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0
        return wire(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4,
                                                      base | mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                                      self.mode.custom_mode, mavlink.MAV_STATE_ACTIVE, 3))


def commands_sent(vehicle: FakeVehicle, command: int) -> int:
    return sum(1 for _, m in vehicle.sent if m.get_type() == "COMMAND_LONG" and m.command == command)


def test_an_exchange_that_went_unanswered_is_asked_again_and_the_answer_ends_it() -> None:
    vehicle = ModeVehicle(step_us=50_000)
    link = connected(vehicle)

    def fifth_time(sent):
        if sent.get_type() == "COMMAND_LONG" and commands_sent(vehicle, ARM) == 5:
            return [mavlink.MAVLink_command_ack_message(ARM, mavlink.MAV_RESULT_ACCEPTED, 0, 0, 255, 190)]
        return []

    vehicle.answer = fifth_time
    link.command(ARM, 1, what="arming")
    assert commands_sent(vehicle, ARM) == 5  # MAVSDK's four sends, then the second exchange's first


def test_an_unanswered_command_whose_effect_the_telemetry_shows_is_not_asked_again() -> None:
    vehicle = ModeVehicle(step_us=50_000)
    link = connected(vehicle)

    def arms_but_every_ack_is_lost(sent):
        vehicle.armed = True
        return []

    vehicle.answer = arms_but_every_ack_is_lost
    link.command(ARM, 1, what="arming", took_effect=lambda: link.view.armed)
    assert commands_sent(vehicle, ARM) == 4


def test_the_vehicle_clock_runs_on_between_stamps_at_the_speedup_the_stamps_show() -> None:
    clock = VehicleClock()
    for i in range(11):  # a stamp every 0.1 s of wall time, 1 s of vehicle time apart: 10x
        clock.on_stamp(i * 1_000_000, 100.0 + 0.1 * i)
    assert clock.speedup == pytest.approx(10.0)
    assert clock.now_us(101.02) == pytest.approx(10_200_000, abs=1)
    assert clock.now_us(105.0, max_ahead_us=500_000) == 10_500_000
    clock.on_stamp(9_000_000, 101.1)  # an older stamp (reordered) changes nothing
    assert clock.now_us(101.0) == 10_000_000


def test_the_ground_station_heartbeat_is_once_a_second_of_the_vehicle_time() -> None:
    sent, now_us = [], [0]
    beat = GcsHeartbeat(sent.append, lambda: now_us[0])
    for now_us[0] in range(0, 10_000_001, 20_000):
        beat.tick()
    assert len(sent) == 11 and {m.type for m in sent} == {mavlink.MAV_TYPE_GCS}


def test_a_mode_the_vehicle_left_on_its_own_is_reported_in_one_line_with_what_it_said() -> None:
    vehicle = ModeVehicle(step_us=50_000)
    link = connected(vehicle)
    vehicle.mode = FlightMode.OFFBOARD
    watch = FailoverWatch(link.view, FlightMode.OFFBOARD)
    link.pump()
    watch.check()
    vehicle.silent_reads = 30  # 1.5 s of the vehicle's time with nothing heard
    vehicle.mode = FlightMode.LOITER
    vehicle.replies = [wire(mavlink.MAVLink_statustext_message(
        mavlink.MAV_SEVERITY_CRITICAL, b"Failsafe: OFFBOARD setpoints lost, holding position"))]
    with pytest.raises(VehicleFailoverError) as raised:
        for _ in range(40):
            link.pump()
            watch.check()
    failover = raised.value.failover
    assert (failover.left, failover.mode, failover.link_lost) == ("OFFBOARD", "LOITER", False)
    assert failover.link_gap_s == pytest.approx(1.55, abs=0.06)
    line = str(raised.value)
    assert "\n" not in line and "left OFFBOARD for LOITER (it holds)" in line and "setpoints lost" in line


def test_after_a_lost_link_the_report_says_what_the_vehicle_did_once_it_is_back() -> None:
    vehicle = ModeVehicle(step_us=50_000, wall_step_s=0.01)
    link = connected(vehicle)
    vehicle.mode = FlightMode.MISSION
    watch = FailoverWatch(link.view, FlightMode.MISSION)
    link.pump()
    watch.check()
    vehicle.silent_reads, vehicle.mode = 300, FlightMode.RTL  # 15 s of vehicle time, 3 s of wall time
    failover = after_link_loss(link, watch)
    assert (failover.left, failover.mode, failover.link_lost) == ("MISSION", "RTL", True)
    assert failover.link_gap_s == pytest.approx(15.05, abs=0.06)
    assert "link lost, then regained: the vehicle left MISSION for RTL (it returns)" in failover.line()


def test_a_link_that_never_comes_back_is_reported_as_such_after_the_wait() -> None:
    vehicle = ModeVehicle(step_us=50_000, wall_step_s=0.01)
    link = connected(vehicle)
    vehicle.silent_reads = 10_000
    failover = after_link_loss(link, FailoverWatch(link.view, FlightMode.OFFBOARD), wait_s=2.0)
    assert failover.mode is None and "not regained" in failover.line()
    assert vehicle.wall_s - 100.0 < 2.5


def test_the_ground_station_heartbeat_goes_on_while_the_vehicle_is_silent() -> None:
    vehicle = ModeVehicle(step_us=50_000, wall_step_s=0.01)  # 5x
    link = connected(vehicle)
    link.tickers.append(GcsHeartbeat(link.send, link.estimated_now_us).tick)
    for _ in range(100):
        link.pump()
    silent_from_us = vehicle.time_us
    vehicle.silent_reads = 100  # 5 s of the vehicle's time, 1 s of wall time
    after_link_loss(link, FailoverWatch(link.view, FlightMode.LOITER))
    during = [t for t, m in vehicle.sent if m.get_type() == "HEARTBEAT" and silent_from_us < t <= silent_from_us + 5e6]
    assert 4 <= len(during) <= 6  # 1 Hz on the vehicle's time as the ground station estimates it


def test_summary_json_says_what_the_vehicle_did_and_the_table_shows_it(tmp_path) -> None:
    failover = Failover("OFFBOARD", "RTL", 31.5, 20.1, ("Data link regained",), link_lost=True)
    record = FlightRecord(takeoff_start_us=1_000_000, takeoff_wall_s=100.0)
    record.positions += [PositionSample(t_us, (1.0, 5.0, 1.5), (0.0, 0.0, 0.0)) for t_us in (0, 2_000_000)]
    trajectory = np.array([[1.0, 5.0, 1.5], [11.0, 5.0, 1.5]])
    facts = FlightFacts("m.txt", trajectory[0], trajectory[-1], 0, "offboard", 4.0, trajectory, 0, 2.0,
                        end_wall_s=100.5, failover=failover.as_dict())
    summary = summarize(record, facts, World(parse_map("boundary 0 0 0 20 10 5\n")))
    summary.write(tmp_path / "summary.json")
    written = json.loads((tmp_path / "summary.json").read_text())["failover"]
    assert written == {"left": "OFFBOARD", "mode": "RTL", "at_s": 31.5, "link_gap_s": 20.1,
                       "vehicle_said": ["Data link regained"], "link_lost": True, "armed": True,
                       "on_ground": False, "from_home_m": None}
    assert not summary.reached_goal and "mode RTL" in summary.table()
