"""MAV_CMD_DO_ORBIT through the real Vehicle on a fake clock: PX4's Orbit mode, its refusals, its status stream."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.flight_area import FlightArea
from autopilot.mission.geometry import NedBox
from sim.geodesy import DEFAULT_HOME, LocalProjection
from sim.mavlink import FlightMode, MavFrame, Px4MainMode, Px4PosctlSubMode, decode_custom_mode
from tests.autopilot_process import in_process_vehicle
from tests.protocol.test_commander import Clock, arm_and_take_off, fly, texts
from tests.protocol.test_commands import command_int, command_long, send, the_ack

pytestmark = pytest.mark.protocol

M = mavlink
ORIGIN = LocalProjection(*DEFAULT_HOME)
AREA = FlightArea(NedBox((-50.0, -50.0, -30.0), (50.0, 50.0, 0.0)))
CENTRE_NED_M = (20.0, -10.0)
RADIUS_M, SPEED_MPS = 5.0, 2.0


def centre_deg(north_m=CENTRE_NED_M[0], east_m=CENTRE_NED_M[1]):
    lat, lon, _ = ORIGIN.to_global(north_m, east_m, 0.0)
    return lat, lon


def do_orbit(vehicle, clock, radius_m=RADIUS_M, north_m=CENTRE_NED_M[0], east_m=CENTRE_NED_M[1], alt_amsl_m=None):
    lat, lon = centre_deg(north_m, east_m)
    alt = DEFAULT_HOME[2] + 5.0 if alt_amsl_m is None else alt_amsl_m
    return the_ack(send(vehicle, command_long(M.MAV_CMD_DO_ORBIT, radius_m, SPEED_MPS, 0, math.nan, lat, lon, alt),
                        clock.now_us))


@pytest.fixture
def vehicle():
    return in_process_vehicle(flight_area=AREA)


@pytest.fixture
def clock():
    return Clock()


def from_centre(vehicle):
    n, e, _ = vehicle.state.pos_ned_m
    return math.hypot(n - CENTRE_NED_M[0], e - CENTRE_NED_M[1]), math.atan2(e - CENTRE_NED_M[1], n - CENTRE_NED_M[0])


def test_do_orbit_flies_onto_the_circle_and_round_it_clockwise_facing_the_centre(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    assert do_orbit(vehicle, clock).result == M.MAV_RESULT_ACCEPTED
    assert vehicle.commander.mode is FlightMode.ORBIT
    assert fly(vehicle, clock, 40.0, until=lambda v: abs(from_centre(v)[0] - RADIUS_M) < 0.3)
    _, bearing0 = from_centre(vehicle)
    fly(vehicle, clock, 5.0)
    distance_m, bearing1 = from_centre(vehicle)
    assert abs(distance_m - RADIUS_M) < 0.5
    assert abs(vehicle.state.pos_ned_m[2] - (-5.0)) < 0.3
    turned = (bearing1 - bearing0) % (2 * math.pi)
    assert 0.5 * SPEED_MPS * 5.0 / RADIUS_M < turned < 1.5 * SPEED_MPS * 5.0 / RADIUS_M  # clockwise, at about 2 m/s
    facing = (bearing1 + math.pi - _yaw(vehicle) + math.pi) % (2 * math.pi) - math.pi
    assert abs(facing) < math.radians(10.0)


def _yaw(vehicle):
    w, x, y, z = vehicle.state.q_wxyz
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def test_the_heartbeat_reports_posctl_orbit_and_orbit_execution_status_streams(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    do_orbit(vehicle, clock)
    seen = []
    for _ in range(1000):
        vehicle.step(clock.now_us)
        clock.now_us += 2000
        seen += [m for _, m in vehicle.drain_outbox()]
    heartbeat = next(m for m in seen if m.get_msgId() == M.MAVLINK_MSG_ID_HEARTBEAT)
    assert decode_custom_mode(heartbeat.custom_mode) == (Px4MainMode.POSCTL, Px4PosctlSubMode.ORBIT)
    status = [m for m in seen if m.get_msgId() == M.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS]
    assert len(status) >= 2 * 2  # 2 s at PX4's rates (2 Hz GCS link, 5 Hz API link)
    lat, lon = centre_deg()
    assert (status[0].radius, status[0].frame) == (RADIUS_M, MavFrame.GLOBAL)
    # COMMAND_LONG carried the centre as float32 degrees: about 0.4 m of resolution
    assert (status[0].x, status[0].y) == pytest.approx((lat * 1e7, lon * 1e7), abs=40)
    assert status[0].z == pytest.approx(DEFAULT_HOME[2] + 5.0, abs=0.01)


def test_orbit_status_stops_when_the_orbit_ends(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    do_orbit(vehicle, clock)
    send(vehicle, command_long(M.MAV_CMD_NAV_RETURN_TO_LAUNCH), clock.now_us)
    seen = []
    for _ in range(1000):
        vehicle.step(clock.now_us)
        clock.now_us += 2000
        seen += [m for _, m in vehicle.drain_outbox()]
    assert not [m for m in seen if m.get_msgId() == M.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS]


def test_a_second_do_orbit_changes_the_running_orbit(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    do_orbit(vehicle, clock)
    fly(vehicle, clock, 2.0)
    assert do_orbit(vehicle, clock, radius_m=-8.0).result == M.MAV_RESULT_ACCEPTED
    assert vehicle.navigator.orbit_status.radius_m == -8.0  # counter-clockwise now
    assert vehicle.commander.mode is FlightMode.ORBIT


def test_orbit_on_the_ground_is_temporarily_rejected_with_px4s_text(vehicle, clock):
    assert do_orbit(vehicle, clock).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    vehicle.commander.arm(vehicle.landed, clock.now_us)
    assert do_orbit(vehicle, clock).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert vehicle.commander.mode is FlightMode.LOITER
    assert any(t.startswith("Orbit command rejected") for t in texts(vehicle))


@pytest.mark.parametrize(("north_m", "radius_m", "wall"), [(45.0, 10.0, "north"), (0.0, 60.0, "south")])
def test_a_circle_leaving_the_world_is_denied_with_the_wall(vehicle, clock, north_m, radius_m, wall):
    arm_and_take_off(vehicle, clock)
    before = vehicle.commander.mode
    assert do_orbit(vehicle, clock, radius_m=radius_m, north_m=north_m, east_m=0.0).result == M.MAV_RESULT_DENIED
    assert vehicle.commander.mode is before
    assert any(f"beyond the world's {wall} edge" in t for t in texts(vehicle))


def test_do_orbit_as_command_int_reads_the_altitude_as_amsl_in_every_frame_as_px4(vehicle, clock):
    """MAVSDK's do_orbit sends its absolute altitude in MAV_FRAME_GLOBAL_RELATIVE_ALT; PX4 reads p7 as AMSL."""
    arm_and_take_off(vehicle, clock)
    lat, lon = centre_deg()
    ack = the_ack(send(vehicle, command_int(M.MAV_CMD_DO_ORBIT, MavFrame.GLOBAL_RELATIVE_ALT, RADIUS_M, SPEED_MPS,
                                            0, math.nan, round(lat * 1e7), round(lon * 1e7), DEFAULT_HOME[2] + 7.0),
                       clock.now_us))
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert vehicle.navigator.orbit_status.centre_ned_m == pytest.approx((*CENTRE_NED_M, -7.0), abs=0.01)


def test_reposition_beyond_a_wall_is_denied_and_said(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    lat, lon = centre_deg(0.0, 80.0)
    ack = the_ack(send(vehicle, command_int(M.MAV_CMD_DO_REPOSITION, MavFrame.GLOBAL_INT, -1, 0, 0, math.nan,
                                            round(lat * 1e7), round(lon * 1e7), DEFAULT_HOME[2] + 3.0), clock.now_us))
    assert ack.result == M.MAV_RESULT_DENIED
    assert any("Reposition denied: the target is 30.0 m beyond the world's east edge" in t for t in texts(vehicle))
    fly(vehicle, clock, 3.0)
    assert abs(vehicle.state.pos_ned_m[1]) < 0.5 and vehicle.sim.crash is None
