"""The ground station's flight pieces that need no vehicle: telemetry view, offboard stream, summary maths."""

import itertools

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs.flight.offboard_stream import SETPOINT_PERIOD_US, OffboardStream, sample_trajectory
from gcs.flight.summary import distance_to_polyline_m, polyline_length_m
from gcs.flight.vehicle_view import VehicleView
from gcs.link.connection import LinkUrl
from gcs.trajectory.types import Trajectory
from sim.errors import UserError
from sim.mavlink import FlightMode

pytestmark = pytest.mark.unit

ENCODER = mavlink.MAVLink(None, srcSystem=3, srcComponent=1)


def decoded(message: mavlink.MAVLink_message, system: int = 3, component: int = 1) -> mavlink.MAVLink_message:
    """The message as a receiver sees it: packed by a sender with these ids and parsed back."""
    encoder = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
    return mavlink.MAVLink(None).parse_buffer(message.pack(encoder))[0]


def heartbeat(armed: bool, custom_mode: int) -> mavlink.MAVLink_message:
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, base, custom_mode,
                                             mavlink.MAV_STATE_ACTIVE, 3)


def test_view_adopts_only_the_wanted_system_and_names_the_other_autopilots() -> None:
    view = VehicleView(wanted_system_id=3)
    view.update(decoded(heartbeat(True, 0), system=7))  # another instance's autopilot, heard first
    view.update(decoded(heartbeat(False, 0), system=9, component=190))  # a ground station, not a vehicle
    view.update(decoded(mavlink.MAVLink_local_position_ned_message(5_000, 1.0, 2.0, -3.0, 0, 0, 0), system=7))
    assert view.system_id is None and view.position is None and not view.armed
    assert view.other_autopilots == {7}
    view.update(decoded(heartbeat(True, FlightMode.MISSION.custom_mode)))
    view.update(decoded(heartbeat(False, 0), system=7))
    assert view.system_id == 3 and view.armed and view.mode is FlightMode.MISSION


def test_view_turns_local_position_into_enu_and_tracks_simulated_time() -> None:
    view = VehicleView(wanted_system_id=3)
    view.update(decoded(heartbeat(False, 0)))
    view.update(decoded(mavlink.MAVLink_local_position_ned_message(12_340, 1.0, 2.0, -3.0, 0.1, 0.2, -0.3)))
    assert view.position.pos_enu_m == pytest.approx((2.0, 1.0, 3.0))
    assert view.position.vel_enu_mps == pytest.approx((0.2, 0.1, 0.3))
    assert view.time_us == 12_340_000


def test_view_stamps_a_mission_item_change_with_the_telemetry_time_before_it() -> None:
    view = VehicleView(wanted_system_id=3)
    view.update(decoded(heartbeat(True, FlightMode.MISSION.custom_mode)))
    position = mavlink.MAVLink_local_position_ned_message
    current = mavlink.MAVLink_mission_current_message
    view.update(decoded(position(40_000, 1.0, 2.0, -3.0, 0, 0, 0)))
    view.update(decoded(current(7, 9, mavlink.MISSION_STATE_ACTIVE, 0)))
    for stamp_ms in (40_100, 42_500):  # a backlog read at once: the same item reported again, time moving on
        view.update(decoded(position(stamp_ms, 1.0, 2.0, -3.0, 0, 0, 0)))
        view.update(decoded(current(7, 9, mavlink.MISSION_STATE_ACTIVE, 0)))
    assert (view.mission_seq, view.mission_seq_since_us, view.time_us) == (7, 40_000_000, 42_500_000)
    view.update(decoded(current(8, 9, mavlink.MISSION_STATE_ACTIVE, 0)))
    assert view.mission_seq_since_us == 42_500_000


def test_view_stamps_a_mission_item_change_from_the_reached_report_of_the_item_before_when_that_came_first() -> None:
    view = VehicleView(wanted_system_id=3)
    view.update(decoded(heartbeat(True, FlightMode.MISSION.custom_mode)))
    position = mavlink.MAVLink_local_position_ned_message
    current, reached = mavlink.MAVLink_mission_current_message, mavlink.MAVLink_mission_item_reached_message
    view.update(decoded(current(7, 9, mavlink.MISSION_STATE_ACTIVE, 0)))
    view.update(decoded(position(40_000, 1.0, 2.0, -3.0, 0, 0, 0)))
    view.update(decoded(reached(7)))  # the MISSION_CURRENT sent with it was lost: the next comes a second later
    for stamp_ms in (40_500, 41_000):
        view.update(decoded(position(stamp_ms, 1.0, 2.0, -3.0, 0, 0, 0)))
        view.update(decoded(reached(7)))  # its repeats say nothing new
    view.update(decoded(current(8, 9, mavlink.MISSION_STATE_ACTIVE, 0)))
    assert (view.mission_seq, view.mission_seq_since_us) == (8, 40_000_000)
    view.update(decoded(position(43_000, 1.0, 2.0, -3.0, 0, 0, 0)))
    view.update(decoded(current(9, 9, mavlink.MISSION_STATE_ACTIVE, 0)))  # no report for item 8 arrived first
    view.update(decoded(reached(8)))
    assert (view.mission_seq, view.mission_seq_since_us) == (9, 43_000_000)


def test_view_counts_only_critical_collision_texts_as_crashes() -> None:
    view = VehicleView(wanted_system_id=3)
    view.update(decoded(heartbeat(True, 0)))
    view.update(decoded(mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_INFO, b"collision avoidance off")))
    assert view.crash_reports == []
    view.update(decoded(mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_EMERGENCY, b"Crash: hit block line 7")))
    assert view.crash_reports == ["Crash: hit block line 7"]


@pytest.mark.parametrize(("health_mask", "healthy", "armable"), [
    (~0, True, True),
    (~mavlink.MAV_SYS_STATUS_PREARM_CHECK, True, False),  # e.g. a stored mission outside the fence
    (~mavlink.MAV_SYS_STATUS_SENSOR_GPS, False, True),
])
def test_view_tells_sensor_health_from_the_pre_arm_checks(health_mask: int, healthy: bool, armable: bool) -> None:
    view = VehicleView(wanted_system_id=3)
    view.update(decoded(heartbeat(False, 0)))
    enabled = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_GPS
               | mavlink.MAV_SYS_STATUS_PREARM_CHECK)
    view.update(decoded(mavlink.MAVLink_sys_status_message(enabled, enabled, enabled & health_mask, 0, 0, 0, 0, 0, 0, 0,
                                                           0, 0, 0)))
    assert (view.sensors_healthy, view.armable) == (healthy, armable)


def straight_trajectory() -> Trajectory:
    t = np.linspace(0.0, 2.0, 101)
    pos = np.stack([t, np.zeros_like(t), np.full_like(t, 1.5)], axis=1)
    vel = np.tile([1.0, 0.0, 0.0], (len(t), 1))
    return Trajectory(t, pos, vel, np.zeros_like(pos))


def test_sample_trajectory_interpolates_and_rests_beyond_the_ends() -> None:
    trajectory = straight_trajectory()
    middle = sample_trajectory(trajectory, 1.005)
    assert middle.pos_enu_m == pytest.approx((1.005, 0.0, 1.5)) and middle.vel_enu_mps == pytest.approx((1, 0, 0))
    after = sample_trajectory(trajectory, 9.0)
    assert after.pos_enu_m == pytest.approx((2.0, 0.0, 1.5)) and after.vel_enu_mps == (0.0, 0.0, 0.0)


def test_offboard_stream_paces_at_50_hz_of_simulated_time_and_sends_ned() -> None:
    stream = OffboardStream(straight_trajectory(), yaw_rad=0.0, target_system=3)
    stream.start_us = 1_000_000
    sent = [m for now in range(1_000_000, 2_000_000, 1_000) if (m := stream.due(now)) is not None]
    assert len(sent) == 1_000_000 // SETPOINT_PERIOD_US
    last = sent[-1]
    assert (last.x, last.y, last.z) == pytest.approx((0.0, 0.98, -1.5))  # ENU (0.98, 0, 1.5) in NED
    assert (last.vx, last.vy) == pytest.approx((0.0, 1.0)) and last.target_system == 3


def test_distance_to_polyline_agrees_with_brute_force(rng: np.random.Generator) -> None:
    polyline = np.cumsum(rng.normal(size=(30, 3)), axis=0)
    points = rng.normal(scale=3.0, size=(200, 3))
    dense = np.concatenate(
        [a + np.linspace(0, 1, 2001)[:, None] * (b - a) for a, b in itertools.pairwise(polyline)]
    )
    brute = np.linalg.norm(points[:, None, :] - dense[None], axis=2).min(axis=1)
    np.testing.assert_allclose(distance_to_polyline_m(points, polyline), brute, atol=5e-3)
    # A dense trajectory and points far from it (a large tracking error): still exact.
    t = np.linspace(0.0, 20.0, 2001)
    curve = np.stack([t, np.sin(t), 0.1 * t], axis=1)
    far = rng.uniform(-5.0, 25.0, size=(500, 3))
    a, b = curve[:-1], curve[1:]
    s = np.clip(np.einsum("nkj,kj->nk", far[:, None] - a, b - a) / np.einsum("kj,kj->k", b - a, b - a), 0.0, 1.0)
    exact = np.linalg.norm(far[:, None] - (a + s[..., None] * (b - a)), axis=2).min(axis=1)
    np.testing.assert_allclose(distance_to_polyline_m(far, curve), exact, rtol=1e-12, atol=1e-12)
    assert polyline_length_m(np.array([[0, 0, 0], [3, 4, 0], [3, 4, 12]])) == pytest.approx(17.0)


@pytest.mark.parametrize("url", ["udp:14550", "tcp:127.0.0.1:5760", "udpin:host:port"])
def test_link_url_rejects_what_it_cannot_open(url: str) -> None:
    with pytest.raises(UserError, match="--connect"):
        LinkUrl.parse(url)


def test_link_url_parses_listen_and_send() -> None:
    assert LinkUrl.parse("udpin:0.0.0.0:14550") == LinkUrl(True, "0.0.0.0", 14550)
    assert LinkUrl.parse("udpout:127.0.0.1:18570") == LinkUrl(False, "127.0.0.1", 18570)
