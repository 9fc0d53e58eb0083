"""The ground station's side of a failsafe: STATUSTEXT chunks joined into one event, a failsafe ends the flight
with its text as the reason, warnings are shown as they arrive, and summary.json lists every event."""

import json

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.telemetry.messages import statustext
from gcs.flight.flight_link import FlightError
from gcs.flight.procedure import FlightProcedure
from gcs.flight.recorder import FlightRecord
from gcs.flight.summary import summarize
from gcs.flight.vehicle_view import VehicleView
from sim.mavlink import MavSeverity
from tests.autopilot_process import over_the_wire
from tests.unit.test_flight_summary import WORLD, facts

pytestmark = pytest.mark.unit

FAILSAFE = "Failsafe activated: data link lost (Hold, then Return in 5 s)"  # 61 characters: two chunks


def vehicle_heard(*texts):
    view = VehicleView()
    view.update(over_the_wire(mavlink.MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3), 1, 1))
    for severity, text in texts:
        for chunk in statustext(int(severity), text):
            view.update(over_the_wire(chunk, 1, 1))
    return view


class Status:
    def __init__(self):
        self.lines = []

    def event(self, text):
        self.lines.append(text)


class Link:
    def __init__(self, view):
        self.view = view


def test_chunks_are_joined_and_a_failsafe_is_recorded():
    view = vehicle_heard((MavSeverity.WARNING, "Low battery level! Return advised"), (MavSeverity.CRITICAL, FAILSAFE))
    assert [e.text for e in view.events] == ["Low battery level! Return advised", FAILSAFE]
    assert view.failsafe_reports == [FAILSAFE]


def test_a_failsafe_ends_the_flight_with_its_text_and_warnings_are_shown():
    view = vehicle_heard((MavSeverity.WARNING, "Low battery level! Return advised"), (MavSeverity.INFO, "Mode RTL"),
                         (MavSeverity.CRITICAL, FAILSAFE))
    status = Status()
    procedure = FlightProcedure(Link(view), None, FlightRecord(), status)
    with pytest.raises(FlightError, match=r"^the vehicle failed safe: Failsafe activated: data link lost \(Hold"):
        procedure._check_crash()
    assert status.lines == ["vehicle: Low battery level! Return advised", f"vehicle: {FAILSAFE}"]


def test_summary_json_lists_the_events(tmp_path):
    view = vehicle_heard((MavSeverity.CRITICAL, FAILSAFE))
    summary = summarize(FlightRecord(), facts(events=tuple(view.events)), WORLD)
    summary.write(tmp_path / "summary.json")
    events = json.loads((tmp_path / "summary.json").read_text())["events"]
    assert events == [{"time_s": 0.0, "severity": "CRITICAL", "text": FAILSAFE}]
