"""Trajectory -> mission: takeoff, speed-tagged waypoints whose polyline is free, land; geodesy and HOME altitudes."""

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs.planning import PlanOptions, plan_flight
from sim.frames import ned_to_enu
from sim.geodesy import LocalProjection
from sim.world import World, load_map
from tests.conftest import SHIPPED_MAPS_DIR

pytestmark = pytest.mark.unit

OPTIONS = PlanOptions(seed=0, max_iterations=1500)


@pytest.fixture(scope="module")
def window_plan():
    world_map = load_map(SHIPPED_MAPS_DIR / "window.txt")
    return world_map, plan_flight(world_map, world_map.start_enu_m, world_map.goal_enu_m, OPTIONS)


def to_enu(item, origin: LocalProjection, home_z_m: float) -> np.ndarray:
    north, east, _ = origin.to_local(item.x / 1e7, item.y / 1e7, origin.ref_alt_m)
    return np.array(ned_to_enu((north, east, -(item.z + home_z_m))))


def test_takeoff_then_speed_and_waypoint_pairs_then_land(window_plan) -> None:
    _, plan = window_plan
    items = plan.mission_items
    assert [item.seq for item in items] == list(range(len(items)))
    assert items[0].command == mavlink.MAV_CMD_NAV_TAKEOFF and items[0].current == 1
    assert items[-1].command == mavlink.MAV_CMD_NAV_LAND
    middle = items[1:-1]
    assert [item.command for item in middle[0::2]] == [mavlink.MAV_CMD_DO_CHANGE_SPEED] * (len(middle) // 2)
    assert [item.command for item in middle[1::2]] == [mavlink.MAV_CMD_NAV_WAYPOINT] * (len(middle) // 2)
    for speed in middle[0::2]:
        assert speed.param1 == 1.0 and 0.0 < speed.param2 <= plan.options.vmax_mps
    for waypoint in middle[1::2]:
        assert waypoint.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        assert waypoint.param1 == 0.0 and 0.0 < waypoint.param2 <= 0.5 and math.isnan(waypoint.param4)
    assert len(items) < 1000


def test_positions_are_the_trajectory_and_altitudes_are_above_home(window_plan) -> None:
    world_map, plan = window_plan
    origin = LocalProjection(*plan.options.home)
    home_z_m = float(plan.home_enu_m[2])
    assert home_z_m == world_map.support_height_m(*plan.start_enu_m, 0.15, 0.15) + 0.25  # the resting centre
    takeoff = to_enu(plan.mission_items[0], origin, home_z_m)
    np.testing.assert_allclose(takeoff, plan.start_enu_m, atol=0.02)
    waypoints = np.array(
        [to_enu(item, origin, home_z_m) for item in plan.mission_items if item.command == mavlink.MAV_CMD_NAV_WAYPOINT]
    )
    np.testing.assert_allclose(waypoints[-1], plan.goal_enu_m, atol=0.02)
    gaps = np.min(np.linalg.norm(waypoints[:, None, :] - plan.trajectory.pos_enu_m[None, :, :], axis=2), axis=1)
    assert gaps.max() < 0.02  # 1e-7 deg is about 1 cm
    land = to_enu(plan.mission_items[-1], origin, home_z_m)
    np.testing.assert_allclose(land[:2], plan.goal_enu_m[:2], atol=0.02)


def test_the_mission_polyline_is_free(window_plan) -> None:
    world_map, plan = window_plan
    world = World(world_map, plan.options.margin_m)
    origin = LocalProjection(*plan.options.home)
    legs = [
        to_enu(item, origin, float(plan.home_enu_m[2]))
        for item in plan.mission_items[:-1]
        if item.command != mavlink.MAV_CMD_DO_CHANGE_SPEED
    ]
    legs = np.array(legs)
    assert world.segments_free(legs[:-1], legs[1:]).all()


def test_leg_speeds_reproduce_the_planned_timing(window_plan) -> None:
    _, plan = window_plan
    origin = LocalProjection(*plan.options.home)
    items = plan.mission_items
    points = np.array(
        [
            to_enu(item, origin, float(plan.home_enu_m[2]))
            for item in items[:-1]
            if item.command != mavlink.MAV_CMD_DO_CHANGE_SPEED
        ]
    )
    speeds = np.array([item.param2 for item in items if item.command == mavlink.MAV_CMD_DO_CHANGE_SPEED])
    leg_s = np.linalg.norm(np.diff(points, axis=0), axis=1) / speeds
    assert leg_s.sum() == pytest.approx(plan.trajectory.duration_s, rel=0.02)
