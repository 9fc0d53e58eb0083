"""The real autopilot flies a planner mission over UDP from takeoff to landing, passing every waypoint.

The mission is what `treehop-gcs` would upload for the forest map: takeoff, DO_CHANGE_SPEED +
NAV_WAYPOINT pairs sampled along the RRT*/B-spline trajectory, land. It goes up with the GCS's
own MissionUploader over a pymavlink connection; then arm, AUTO.MISSION, and watch
LOCAL_POSITION_NED and MISSION_ITEM_REACHED until the vehicle has landed and disarmed.
"""

import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs.planning import PlanOptions, plan_flight
from sim.geodesy import DEFAULT_HOME, LocalProjection
from sim.world import load_map
from tests.autopilot_process import ORIGIN_AT_DEFAULT_HOME, mavlink_client, running_autopilot
from tests.conftest import SHIPPED_MAPS_DIR
from tests.mission_client import command, from_vehicle, is_armed, upload

INSTANCE = 21
FOREST = SHIPPED_MAPS_DIR / "forest.txt"
SPEEDUP = 10

pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]


def distance_to_track(point: np.ndarray, track: np.ndarray) -> float:
    """Closest approach of the flown polyline `track` (N,3) to `point` (3,)."""
    a, b = track[:-1], track[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", point - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(a + t[:, None] * ab - point, axis=1).min())


def test_a_planned_mission_is_flown_through_every_waypoint_and_lands():
    world_map = load_map(FOREST)
    plan = plan_flight(world_map, world_map.start_enu_m, world_map.goal_enu_m, PlanOptions(seed=1, max_iterations=1500))
    items = plan.mission_items
    # the plan's mission has the map's origin at PX4's default home (PlanOptions.home): the vehicle's map goes there
    with running_autopilot(INSTANCE, FOREST, world_map.start_enu_m, speedup=SPEEDUP,
                           extra_args=ORIGIN_AT_DEFAULT_HOME) as ap:
        mav = mavlink_client(ap)
        assert mav.wait_heartbeat(timeout=5) is not None
        upload(mav, ap, items)
        command(mav, ap, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
        command(mav, ap, mavlink.MAV_CMD_DO_SET_MODE, 1.0, 4.0, 4.0)
        track, reached, armed = [], [], True
        deadline = time.monotonic() + 120.0
        while armed and time.monotonic() < deadline:
            msg = from_vehicle(mav, ap, ["LOCAL_POSITION_NED", "MISSION_ITEM_REACHED", "HEARTBEAT", "STATUSTEXT"], 0.5)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "LOCAL_POSITION_NED":
                track.append((msg.x, msg.y, msg.z))
            elif kind == "MISSION_ITEM_REACHED" and msg.seq not in reached:
                reached.append(msg.seq)
            elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                armed = is_armed(msg)
            elif kind == "STATUSTEXT":
                assert "Crash" not in msg.text and "Failsafe" not in msg.text, msg.text
        mav.close()
    assert not armed, "the vehicle did not land and disarm in time"
    assert reached == list(range(len(items)))
    track_ned = np.array(track)
    projection = LocalProjection(*DEFAULT_HOME)
    home_down_m = -plan.home_enu_m[2]
    for item in items:
        if item.command != mavlink.MAV_CMD_NAV_WAYPOINT:
            continue
        north, east, _ = projection.to_local(item.x / 1e7, item.y / 1e7, DEFAULT_HOME[2])
        waypoint = np.array([north, east, home_down_m - item.z])
        assert distance_to_track(waypoint, track_ned) <= item.param2, (item.seq, distance_to_track(waypoint, track_ned))
    land = items[-1]
    north, east, _ = projection.to_local(land.x / 1e7, land.y / 1e7, DEFAULT_HOME[2])
    assert np.hypot(track_ned[-1, 0] - north, track_ned[-1, 1] - east) < 0.3
