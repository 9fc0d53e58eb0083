"""SYS_STATUS's geofence bits (MAV_SYS_STATUS_GEOFENCE), as MAVProxy reads them: present while some limit
exists (the map, GF_MAX_HOR_DIST / GF_MAX_VER_DIST, an uploaded fence), enabled while GF_ACTION acts, healthy
until the vehicle is outside (or about to leave) the fence."""

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.flight_area import FlightArea
from autopilot.mission.geometry import NedBox
from autopilot.navigator.geofence import GeofenceStatus
from autopilot.telemetry.health import sensor_bits
from autopilot.telemetry.messages import BUILDERS
from autopilot.vehicle import FENCE_STATUS_PERIOD_US
from sim.geodesy import DEFAULT_HOME
from sim.mavlink import DEG_E7, MavCmd, MavFrame, MavMissionType, MissionItem
from sim.quadrotor import PHYSICS_DT_US
from tests.autopilot_process import in_process_vehicle

pytestmark = pytest.mark.protocol

M = mavlink
GEOFENCE = M.MAV_SYS_STATUS_GEOFENCE
AREA = FlightArea(NedBox((-40.0, -40.0, -30.0), (40.0, 40.0, 0.0)))


def fence_bits(vehicle):
    """(present, enabled, healthy) of the geofence bit in the SYS_STATUS the vehicle sends once its commander has
    taken the fence's status again (as PX4's health report is the commander's), at most FENCE_STATUS_PERIOD_US on."""
    for _ in range(FENCE_STATUS_PERIOD_US // PHYSICS_DT_US):
        vehicle.step(vehicle.sim.time_us)
    vehicle.drain_outbox()
    msg = BUILDERS[M.MAVLINK_MSG_ID_SYS_STATUS](vehicle._snapshot())
    fields = (msg.onboard_control_sensors_present, msg.onboard_control_sensors_enabled,
              msg.onboard_control_sensors_health)
    return tuple(bool(field & GEOFENCE) for field in fields)


@pytest.mark.parametrize(("status", "bits"), [
    (None, (False, False, False)),
    (GeofenceStatus(False, False, True), (False, False, False)),
    (GeofenceStatus(True, True, True), (True, True, True)),
    (GeofenceStatus(True, False, True), (True, False, True)),
    (GeofenceStatus(True, True, False), (True, True, False)),
])
def test_sensor_bits_carry_the_geofence_status(status, bits):
    present, enabled, health = sensor_bits(prearm_ok=True, battery_ok=True, fence=status)
    assert (bool(present & GEOFENCE), bool(enabled & GEOFENCE), bool(health & GEOFENCE)) == bits
    others = sensor_bits(prearm_ok=True, battery_ok=True)
    assert (present & ~GEOFENCE, enabled & ~GEOFENCE, health & ~GEOFENCE) == others


def test_without_a_map_or_a_limit_there_is_no_fence():
    assert fence_bits(in_process_vehicle(instance=5)) == (False, False, False)


def test_the_map_is_a_fence_that_is_always_present():
    vehicle = in_process_vehicle(instance=5, flight_area=AREA)
    assert fence_bits(vehicle) == (True, True, True)
    vehicle.store.set("GF_ACTION", 0)  # "none": the fence is there, nothing acts on a breach
    assert fence_bits(vehicle) == (True, False, True)


@pytest.mark.parametrize("limit", ["GF_MAX_HOR_DIST", "GF_MAX_VER_DIST"])
def test_a_distance_limit_is_a_fence_and_leaving_it_clears_the_health_bit(limit):
    vehicle = in_process_vehicle(instance=5)
    vehicle.store.set(limit, 20.0)
    assert fence_bits(vehicle) == (True, True, True)
    far = (100.0, 0.0, 0.0) if limit == "GF_MAX_HOR_DIST" else (0.0, 0.0, 100.0)
    vehicle.geofence.home_ned_m = far  # home moved away: the vehicle is now beyond the limit from it
    assert fence_bits(vehicle) == (True, True, False)
    vehicle.store.set(limit, 0.0)
    assert fence_bits(vehicle) == (False, False, False)


def test_an_uploaded_fence_is_present_and_standing_in_its_exclusion_zone_is_unhealthy():
    vehicle = in_process_vehicle(instance=5)
    lat, lon = (round(deg * DEG_E7) for deg in DEFAULT_HOME[:2])
    circle = MissionItem(0, MavFrame.GLOBAL, MavCmd.NAV_FENCE_CIRCLE_EXCLUSION, 0, 1, 10.0, 0.0, 0.0, 0.0,
                         lat, lon, 0.0, MavMissionType.FENCE)
    vehicle.fence_store.replace((circle,))
    assert fence_bits(vehicle) == (True, True, False)
    vehicle.fence_store.clear()
    assert fence_bits(vehicle) == (False, False, False)
