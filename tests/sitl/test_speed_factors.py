"""Scenario 15 of reliability.md section 7: one square mission flown alike at speed factors 1, 10 and 20.

Take-off to 10 m, four 20 m legs at 5 m/s, return to launch, in the default world (PX4 SITL's open
field) against the real autopilot over UDP, as PX4's autopilot_tester flies at `--speed-factor`. At
every factor: the cross-track error stays under 5 m, the mission is done within 60 s of simulated
time, the return ends within 10 m of home at most 1 m up, and the vehicle disarms. The three flights
agree: the vehicle is stepped the same at any factor; only the simulated instant a command arrives
at moves, and with it what the estimator has settled on by then.
"""

from dataclasses import dataclass

import numpy as np
import pytest

from gcs.flight.summary import distance_to_polyline_m
from sim.geodesy import DEFAULT_HOME, LocalProjection
from sim.mavlink import DEG_E7, MavCmd, MavFrame, MissionItem
from tests.autopilot_process import mavlink_client, running_autopilot
from tests.mission_client import command, from_vehicle, is_armed, upload

FACTORS = (1, 10, 20)
FIRST_INSTANCE = 180
INSTANCES = tuple(FIRST_INSTANCE + i for i in range(len(FACTORS)))
pytestmark = [pytest.mark.sitl, pytest.mark.instances(*INSTANCES)]

ALTITUDE_M, LEG_M, SPEED_MPS = 10.0, 20.0, 5.0
CORNERS_NE_M = ((LEG_M, 0.0), (LEG_M, LEG_M), (0.0, LEG_M), (0.0, 0.0))
ACCEPTANCE_RADIUS_M = 1.0
FLIGHT_SIM_S = 150.0
"""Simulated seconds the flight may take before the test gives up (about 50 are needed)."""
# Scenario 15's pass marks, then how closely two factors' flights must agree.
CROSS_TRACK_MAX_M, MISSION_MAX_S, HOME_MAX_M, LANDED_MAX_UP_M = 5.0, 60.0, 10.0, 1.0
AGREE_S, AGREE_M = 1.0, 0.5


@dataclass(frozen=True)
class SquareFlight:
    mission_s: float
    """From the arming to the last corner reached, simulated."""
    cross_track_max_m: float
    landed_ne_m: tuple[float, float]
    landed_up_m: float


def square_mission() -> list[MissionItem]:
    projection = LocalProjection(*DEFAULT_HOME)
    def item(seq: int, command_id: MavCmd, params=(0.0, 0.0, 0.0, float("nan")), north_east=(0.0, 0.0)):
        lat, lon, _ = projection.to_global(*north_east, -ALTITUDE_M)
        return MissionItem(seq, MavFrame.GLOBAL_RELATIVE_ALT_INT, command_id, int(seq == 0), 1, *params,
                           round(lat * DEG_E7), round(lon * DEG_E7), ALTITUDE_M)
    items = [item(0, MavCmd.NAV_TAKEOFF), item(1, MavCmd.DO_CHANGE_SPEED, (1.0, SPEED_MPS, -1.0, 0.0))]
    items += [item(2 + i, MavCmd.NAV_WAYPOINT, (0.0, ACCEPTANCE_RADIUS_M, 0.0, float("nan")), corner)
              for i, corner in enumerate(CORNERS_NE_M)]
    return items + [item(len(items), MavCmd.NAV_RETURN_TO_LAUNCH)]


def fly_square(instance: int, factor: float) -> SquareFlight:
    items = square_mission()
    last_corner = len(items) - 2
    with running_autopilot(instance, None, None, speedup=factor) as ap:
        mav = mavlink_client(ap)
        assert mav.wait_heartbeat(timeout=5) is not None
        upload(mav, ap, items)
        command(mav, ap, MavCmd.COMPONENT_ARM_DISARM, 1.0)
        command(mav, ap, MavCmd.MISSION_START, 0.0, float(len(items) - 1))
        track, on_legs, armed_ms, corner_ms, now_ms = [], [], None, None, 0
        armed = True
        while armed and (armed_ms is None or now_ms - armed_ms < FLIGHT_SIM_S * 1e3):
            msg = from_vehicle(mav, ap, ["LOCAL_POSITION_NED", "MISSION_ITEM_REACHED", "HEARTBEAT", "STATUSTEXT"],
                               5.0)
            assert msg is not None, "the vehicle fell silent for 5 s"
            kind = msg.get_type()
            if kind == "LOCAL_POSITION_NED":
                now_ms = msg.time_boot_ms
                track.append((msg.x, msg.y, msg.z))
                if corner_ms is None and len(track) > 1 and -msg.z > ALTITUDE_M - ACCEPTANCE_RADIUS_M:
                    on_legs.append(track[-1])
            elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                armed = is_armed(msg)
                armed_ms = now_ms if armed and armed_ms is None else armed_ms
            elif kind == "MISSION_ITEM_REACHED" and msg.seq == last_corner and corner_ms is None:
                corner_ms = now_ms
            elif kind == "STATUSTEXT":
                assert "Crash" not in msg.text and "Failsafe" not in msg.text, msg.text
    assert not armed, f"still armed {FLIGHT_SIM_S:g} s of simulated time after arming"
    assert armed_ms is not None and corner_ms is not None, "the last corner was never reached"
    # The legs' polyline starts above the take-off point: from there the mission flies the square.
    square = np.array([(0.0, 0.0, -ALTITUDE_M)] + [(n, e, -ALTITUDE_M) for n, e in CORNERS_NE_M])
    cross_track_m = distance_to_polyline_m(np.array(on_legs), square)
    north, east, down = track[-1]
    return SquareFlight((corner_ms - armed_ms) * 1e-3, float(cross_track_m.max()), (north, east), -down)


def test_a_square_mission_flies_alike_at_speed_factors_1_10_and_20() -> None:
    flights = {factor: fly_square(instance, factor) for instance, factor in zip(INSTANCES, FACTORS, strict=True)}
    for factor, flight in flights.items():
        assert flight.cross_track_max_m < CROSS_TRACK_MAX_M, (factor, flight)
        assert flight.mission_s <= MISSION_MAX_S, (factor, flight)
        assert np.hypot(*flight.landed_ne_m) < HOME_MAX_M and flight.landed_up_m <= LANDED_MAX_UP_M, (factor, flight)
    reference = flights[FACTORS[0]]
    for factor, flight in flights.items():
        assert abs(flight.mission_s - reference.mission_s) <= AGREE_S, (factor, flight, reference)
        assert abs(flight.cross_track_max_m - reference.cross_track_max_m) <= AGREE_M, (factor, flight, reference)
        assert np.hypot(*np.subtract(flight.landed_ne_m, reference.landed_ne_m)) <= AGREE_M, (factor, flight, reference)
