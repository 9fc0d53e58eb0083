"""The flight summary of an interrupted flight, and the autopilot's .tlog (each packet once, with its link)."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from autopilot.main import _send
from autopilot.tlog import TlogWriter
from gcs.flight.recorder import FlightRecord
from gcs.flight.summary import FlightFacts, summarize
from gcs.flight.vehicle_view import PositionSample
from sim.world import World, parse_map

pytestmark = pytest.mark.unit

WORLD = World(parse_map("boundary 0 0 0 20 10 5\nblock 8 0 0 9 3 5 0 0 0\n"))
PLAN_ENU_M = np.array([[1.0, 5.0, 1.5], [11.0, 5.0, 1.5]])


def interrupted_record() -> FlightRecord:
    """Took off at 1 s, followed the plan from 3 s, interrupted at 5 s halfway along: never landed."""
    record = FlightRecord(takeoff_start_us=1_000_000, follow_start_us=3_000_000, takeoff_wall_s=100.0)
    for i in range(0, 51):
        t_us = i * 100_000
        x_m = 1.0 if t_us < 3_000_000 else 1.0 + (t_us - 3_000_000) * 2.5e-6
        record.positions.append(PositionSample(t_us, (x_m, 5.2, 1.5 if t_us >= 1_000_000 else 0.0), (0.0, 0.0, 0.0)))
    return record


def facts(**kw) -> FlightFacts:
    return FlightFacts("m.txt", PLAN_ENU_M[0], PLAN_ENU_M[-1], 0, "mission", 20.0, PLAN_ENU_M, 0, 2.0, **kw)


def test_an_interrupted_flight_reports_what_was_flown(tmp_path) -> None:
    summary = summarize(interrupted_record(), facts(interrupted=True, end_wall_s=100.2), WORLD)
    assert summary.interrupted and not summary.reached_goal
    assert summary.flight_time_s == pytest.approx(4.0)
    assert summary.flown_length_m == pytest.approx(1.5 + 5.0)  # the climb, then 5 m along the plan
    assert summary.tracking_rms_m == pytest.approx(0.2) and summary.tracking_max_m == pytest.approx(0.2)
    assert summary.final_distance_m == pytest.approx(math.hypot(5.0, 0.2))  # where it was last heard of
    assert summary.achieved_speedup == pytest.approx(4.0 / 0.2)
    summary.write(tmp_path / "summary.json")
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["interrupted"] is True
    assert all(written[k] is not None and written[k] > 0 for k in
               ("flight_time_s", "flown_length_m", "tracking_rms_m", "tracking_max_m", "achieved_speedup"))


def test_tracking_of_an_interrupted_flight_stops_where_the_user_stopped_it() -> None:
    record = interrupted_record()
    record.interrupted_us = 4_000_000  # then the interrupt landing: off the plan, not tracking
    record.positions += [PositionSample(5_000_000 + i * 100_000, (6.0, 7.0, 1.5 - 0.1 * i), (0.0, 0.0, 0.0))
                         for i in range(1, 16)]
    summary = summarize(record, facts(interrupted=True, end_wall_s=100.5), WORLD)
    assert summary.tracking_max_m == pytest.approx(0.2)
    assert summary.final_distance_m == pytest.approx(math.hypot(7.5, 0.2))  # at 4 s, 2.5 m along the plan
    assert summary.flight_time_s == pytest.approx(5.5)


def test_a_flight_interrupted_before_take_off_has_no_figures_for_what_never_happened(tmp_path) -> None:
    record = FlightRecord(positions=[PositionSample(t, (1.0, 5.0, 0.0), (0.0, 0.0, 0.0)) for t in (0, 100_000)])
    summary = summarize(record, facts(interrupted=True, end_wall_s=1.0), WORLD)
    summary.write(tmp_path / "summary.json")
    written = json.loads((tmp_path / "summary.json").read_text())
    assert [written[k] for k in ("flight_time_s", "tracking_rms_m", "achieved_speedup")] == [None, None, None]
    assert "flight_time_s" in summary.table() and " -\n" in summary.table() + "\n"


def test_a_landing_seen_late_began_where_the_vehicle_came_closest_to_the_goal() -> None:
    # Over the goal at 2 m up from 4 s, then descending at 1 m/s from 5 s; the change of item arrived at 6.5 s.
    def at(t_s: float) -> PositionSample:
        up_m = 2.0 - max(0.0, t_s - 5.0)
        return PositionSample(round(t_s * 1e6), (min(10.0, 8.0 + 0.5 * t_s), 5.0, up_m), (0.0, 0.0, 0.0))

    record = FlightRecord(positions=[at(0.1 * k) for k in range(80)])
    goal = np.array([10.0, 5.0, 2.0])
    began_us = record.closest_approach_us(goal, 0, 6_500_000)
    assert 4_000_000 <= began_us <= 5_000_000
    assert record.closest_approach_us(goal, 9_000_000, 9_500_000) == 9_500_000  # nothing recorded: the end itself


class RecordingLink:
    def __init__(self, tlog: TlogWriter, link_id: int) -> None:
        self.tlog, self.link_id, self.sent = tlog, link_id, 0
        self.encoder = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)

    def send(self, msg, now_us: int, record: bool = True) -> None:
        self.sent += 1
        if record:
            self.tlog.write(msg.pack(self.encoder), now_us, self.link_id)


def test_a_message_for_every_link_is_recorded_once_and_a_link_s_own_with_its_id(tmp_path) -> None:
    tlog = TlogWriter(tmp_path / "flight.tlog", epoch_unix_us=1_700_000_000_000_000)
    links = [RecordingLink(tlog, 0), RecordingLink(tlog, 1)]
    text = mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_INFO, b"Armed")
    ack = mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_RESULT_ACCEPTED)
    vehicle = SimpleNamespace(drain_outbox=lambda: [(None, text), (1, ack)])
    _send(SimpleNamespace(vehicle=vehicle, links=links), 2_000_000)
    tlog.close()
    assert [link.sent for link in links] == [1, 2]
    log = mavutil.mavlink_connection(str(tmp_path / "flight.tlog"), dialect="common")
    read = []
    while (msg := log.recv_match(blocking=False)) is not None:
        read.append((msg.get_type(), msg._link))
    assert read == [("STATUSTEXT", 0), ("COMMAND_ACK", 1)]


def test_tlog_stamps_stay_in_time_order_when_links_share_a_microsecond(tmp_path) -> None:
    tlog = TlogWriter(tmp_path / "flight.tlog", epoch_unix_us=1_700_000_000_000_000)
    encoder = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    for link_id in (1, 0, 1, 0):
        tlog.write(mavlink.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(encoder), 5_000, link_id)
    tlog.close()
    log = mavutil.mavlink_connection(str(tmp_path / "flight.tlog"), dialect="common")
    stamps, links = [], []
    while (msg := log.recv_match(blocking=False)) is not None:
        stamps.append(msg._timestamp)
        links.append(msg._link)
    assert links == [1, 0, 1, 0] and all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
    assert stamps[-1] - stamps[0] < 20e-6
