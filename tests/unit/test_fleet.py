"""Several vehicles in one world: numbered map lines, where each starts, and contact between them as a crash."""

import numpy as np
import pytest

from autopilot.assembly import assemble_vehicle, spawn_point
from autopilot.fleet import Fleet
from autopilot.params import ParamStore
from autopilot.telemetry.streams import GCS_RATES_HZ, ONBOARD_RATES_HZ
from sim.errors import UserError
from sim.geodesy import DEFAULT_HOME, projection_placing
from sim.quadrotor import DEFAULT_PRESET, PHYSICS_DT_US, load_vehicle
from sim.quadrotor.fleet_contact import touching_pairs
from sim.world import MapError, World, parse_map
from sim.world.fleet import FLEET_SPACING_M, fleet_points

pytestmark = pytest.mark.unit

PARAMS = load_vehicle(DEFAULT_PRESET)
HALF = PARAMS.box_half_extents_m
SEPARATION_M = 2.0 * float(np.linalg.norm(HALF))
OPEN = "boundary 0 0 0 20 20 6\n"


def _world(text: str) -> World:
    return World(parse_map(text), margin_m=0.0, vehicle_half_extents_m=HALF)


def test_numbered_lines_give_each_vehicle_its_point_and_vehicle_0_falls_back_on_the_plain_line():
    world_map = parse_map(OPEN + "# start 2 2 1\n# start 1 5 5 1\n# goal 1 8 8 2\n")
    np.testing.assert_array_equal(world_map.vehicle_endpoint_enu_m("start", 0), [2, 2, 1])
    np.testing.assert_array_equal(world_map.vehicle_endpoint_enu_m("start", 1), [5, 5, 1])
    assert world_map.vehicle_endpoint_enu_m("goal", 0) is None
    assert world_map.has_numbered("goal") and world_map.has_numbered("start")


@pytest.mark.parametrize(("lines", "problem"), [
    ("# start 2 2 1\n# start 0 3 3 1\n", "<map>:3: a second '# start 0' line (the first is on line 2)"),
    ("# goal 1 2 2 1\n# goal 1 3 3 1\n", "<map>:3: a second '# goal 1' line (the first is on line 2)"),
    ("# start -1 2 2 1\n", "the vehicle number K is '-1'"),
])
def test_a_vehicle_given_two_points_or_a_bad_number_is_a_map_error(lines: str, problem: str):
    with pytest.raises(MapError, match=problem.replace("(", r"\(").replace(")", r"\)")):
        parse_map(OPEN + lines)


def test_without_numbered_lines_the_vehicles_stand_every_3_m_north_skipping_occupied_points():
    # a block on the second point of the line: that vehicle moves on to the third
    world = _world(OPEN + "block 1 4 0 3 6 3 0 0 0\n# start 2 2 1\n")
    points = fleet_points(world, [], 3, "start", SEPARATION_M)
    np.testing.assert_allclose(points, [[2, 2, 1], [2, 2 + 2 * FLEET_SPACING_M, 1], [2, 2 + 3 * FLEET_SPACING_M, 1]])


def test_numbered_lines_are_used_and_each_vehicle_needs_one():
    world = _world(OPEN + "# start 0 2 2 1\n# start 1 9 2 1\n")
    np.testing.assert_allclose(fleet_points(world, [], 2, "start", SEPARATION_M), [[2, 2, 1], [9, 2, 1]])
    with pytest.raises(UserError, match=r"no '# start 2 X Y Z' line for vehicle 2"):
        fleet_points(world, [], 3, "start", SEPARATION_M)


def test_points_whose_boxes_would_touch_or_that_do_not_fit_are_user_errors():
    world = _world(OPEN + "# start 0 2 2 1\n# start 1 2.3 2 1\n")
    with pytest.raises(UserError, match="vehicle 0's and vehicle 1's start .* closer than"):
        fleet_points(world, [], 2, "start", SEPARATION_M)
    with pytest.raises(UserError, match="2 --goal points for 3 vehicles"):
        fleet_points(world, [np.array([1.0, 1, 1])] * 2, 3, "goal", SEPARATION_M)
    with pytest.raises(UserError, match="no free start for vehicle 6"):
        fleet_points(_world(OPEN), [np.array([2.0, 2, 1])], 8, "start", SEPARATION_M)


def test_boxes_touch_when_they_overlap_on_every_axis():
    a, b = (0.0, 0.0, -1.0), (2 * HALF[1], 0.0, -1.0)  # north offset = the two boxes' north half extents
    assert touching_pairs([a, b], [HALF, HALF]) == [(0, 1)]
    assert touching_pairs([a, (2 * HALF[1] + 1e-6, 0.0, -1.0)], [HALF, HALF]) == []
    assert touching_pairs([a, (0.0, 0.0, -1.0 - 2 * HALF[2] - 1e-6), (0.0, 0.0, -1.0)], [HALF] * 3) == [(0, 2)]


def _vehicle(world_map, start, system_id):
    spawn = spawn_point(world_map, PARAMS, start)
    origin = projection_placing(spawn.ground_ned_m, DEFAULT_HOME)
    vehicle, _ = assemble_vehicle(spawn, ParamStore.default(PARAMS), origin, system_id,
                                  [GCS_RATES_HZ, ONBOARD_RATES_HZ], 0.0, 1_000_000, seed=0)
    return vehicle


def test_two_vehicles_in_contact_both_crash_in_that_step_and_each_names_the_other():
    world_map = parse_map(OPEN)
    near = (5.0 + HALF[0], 5.0, 1.0)  # the second box's west face on the first one's east face
    vehicles = [_vehicle(world_map, (5.0, 5.0, 1.0), 171), _vehicle(world_map, near, 172)]
    fleet = Fleet(vehicles, [170, 171])
    fleet.step(0)
    crashes = [v.sim.crash for v in vehicles]
    assert crashes[0] is not None and crashes[1] is not None
    assert crashes[0].what == "the vehicle of instance 171"
    assert crashes[1].what == "the vehicle of instance 170"
    assert crashes[0].time_us == PHYSICS_DT_US
    for _ in range(30):  # the commander reports it at its next tick
        fleet.step(vehicles[0].sim.time_us)
    texts = [e.text for e in vehicles[0].drain_events()]
    assert "Crash: the vehicle hit the vehicle of instance 171" in texts
    assert all(len(text) <= 50 for text in texts)  # one STATUSTEXT each


def test_vehicles_apart_fly_on_as_alone():
    world_map = parse_map(OPEN)
    vehicles = [_vehicle(world_map, (5.0, 5.0, 1.0), 1), _vehicle(world_map, (5.0, 8.0, 1.0), 2)]
    fleet = Fleet(vehicles, [0, 1])
    for _ in range(10):
        fleet.step(vehicles[0].sim.time_us)
    assert all(v.sim.crash is None for v in vehicles)
    assert vehicles[1].sim.time_us == 10 * PHYSICS_DT_US
