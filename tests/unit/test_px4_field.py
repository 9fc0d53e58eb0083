"""The default world (PX4 SITL's open field) holds every place MAVSDK-Python's examples fly to; a map is placed
with its start at the home."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.geodesy import DEFAULT_HOME, LocalProjection, projection_placing
from sim.world import World, check_endpoint, px4_field
from sim.world.px4_field import PX4_FIELD_HALF_WIDTH_M

pytestmark = pytest.mark.unit

# (latitude, longitude, metres above home) of every point MAVSDK-Python's examples use, relative to PX4's home.
EXAMPLE_POINTS = {
    "mission.py waypoint 1": (47.398039859999997, 8.5455725400000002, 25.0),
    "mission.py waypoint 2": (47.398036222362471, 8.5450146439425509, 25.0),
    "mission.py waypoint 3": (47.397825620791885, 8.5450092830163271, 25.0),
    "mission_raw.py waypoint 1": (47.40271757, 8.54285027, 30.0),
    "mission_raw.py waypoint 2": (47.40271757, 8.54361892, 30.0),
    "example-mission.plan waypoint 2": (47.39871817095695, 8.545497855290222, 50.0),
    "example-mission.plan waypoint 3": (47.398700886684885, 8.544924200005596, 50.0),
    "example-mission.plan waypoint 4": (47.39774277601443, 8.544925937372682, 50.0),
    "example-mission.plan rally point 1": (47.3975777095593, 8.545262530782963, 1.0),
    "example-mission.plan rally point 2": (47.39882862292046, 8.545234383318984, 1.0),
    "goto.py": (47.397606, 8.543060, 20.0),
    "do_orbit.py centre": (47.398036222362471, 8.5450146439425509, 10.0),
}
VEHICLE_HALF_EXTENTS_M = (0.15, 0.15, 0.25)


def test_the_field_is_an_open_boundary_centred_on_the_start():
    field = px4_field()
    assert field.blocks == () and field.path is None and "default world" in field.name
    assert np.array_equal(field.start_enu_m[:2], [0.0, 0.0])
    assert np.allclose(field.boundary.min_m[:2], -field.boundary.max_m[:2])
    assert field.support_height_m(0.0, 0.0, float(field.start_enu_m[2]), 0.15, 0.15) == 0.0
    check_endpoint(World(field, margin_m=0.0, vehicle_half_extents_m=VEHICLE_HALF_EXTENTS_M), field.start_enu_m)


@pytest.mark.parametrize("name", sorted(EXAMPLE_POINTS))
def test_every_example_point_is_free_space_in_the_field(name):
    lat, lon, up_m = EXAMPLE_POINTS[name]
    north_m, east_m, _ = LocalProjection(*DEFAULT_HOME).to_local(lat, lon, DEFAULT_HOME[2])
    world = World(px4_field(), margin_m=0.5, vehicle_half_extents_m=VEHICLE_HALF_EXTENTS_M)
    # with room to brake from 10 m/s (about 20 m) before any wall
    assert max(abs(north_m), abs(east_m)) < PX4_FIELD_HALF_WIDTH_M - 20.0
    assert world.points_free(np.array([[east_m, north_m, up_m]]))[0]


def test_a_point_beyond_the_field_is_not_free():
    world = World(px4_field(), margin_m=0.0, vehicle_half_extents_m=VEHICLE_HALF_EXTENTS_M)
    assert not world.points_free(np.array([[PX4_FIELD_HALF_WIDTH_M + 1.0, 0.0, 5.0]]))[0]
    with pytest.raises(Exception, match="outside the map boundary"):
        check_endpoint(world, (0.0, PX4_FIELD_HALF_WIDTH_M + 1.0, 1.0))


offsets_m = st.floats(-3000.0, 3000.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(offsets_m, offsets_m, st.floats(-50.0, 50.0, allow_nan=False))
def test_placing_puts_the_local_point_exactly_at_the_global_point(north_m, east_m, down_m):
    projection = projection_placing((north_m, east_m, down_m), DEFAULT_HOME)
    assert projection.to_local(*DEFAULT_HOME) == pytest.approx((north_m, east_m, down_m), abs=1e-4)
    lat, lon, alt = projection.to_global(north_m, east_m, down_m)
    assert (lat, lon) == pytest.approx(DEFAULT_HOME[:2], abs=1e-9) and alt == pytest.approx(DEFAULT_HOME[2], abs=1e-9)


def test_placing_beats_a_reversed_offset():
    # Reversing the offset from the home misses by millimetres because meridians converge; placing does not.
    offset = (553.0, -206.0, 0.0)
    reversed_origin = LocalProjection(*LocalProjection(*DEFAULT_HOME).to_global(-offset[0], -offset[1], 0.0))
    miss_m = math.dist(reversed_origin.to_local(*DEFAULT_HOME)[:2], offset[:2])
    placed = projection_placing(offset, DEFAULT_HOME)
    assert miss_m > 1e-3 and math.dist(placed.to_local(*DEFAULT_HOME)[:2], offset[:2]) < 1e-5


def test_placing_a_bad_home_raises_value_error():
    with pytest.raises(ValueError, match="latitude"):
        projection_placing((0.0, 0.0, 0.0), (100.0, 8.0, 400.0))
