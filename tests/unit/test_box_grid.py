"""The planner's grid of nearby boxes answers every point and segment query exactly as World does."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs.planner.box_grid import BoxGrid
from gcs.planner.validity import MotionValidator, StateValidityChecker
from sim.world import World
from tests.unit.test_world_queries import box_corners, make_map, point

pytestmark = pytest.mark.unit


@settings(max_examples=80, deadline=None)
@given(st.lists(box_corners, max_size=8), st.lists(st.tuples(point, point), min_size=1, max_size=12))
def test_grid_answers_as_world(corners, segments):
    """Half-metre coordinates put points and segment ends on box faces and cell borders; segments span
    one cell, several, or more than the grid walks (World answers those)."""
    world = World(make_map(corners), margin_m=0.25, vehicle_half_extents_m=(0.1, 0.2, 0.3))
    grid = BoxGrid(world)
    for a, b in segments:
        assert grid.point_free(a) == world.point_free(a)
        assert grid.segment_free(a, b) == world.segment_free(a, b)
        assert grid.segment_free(b, a) == world.segment_free(b, a)


def test_the_validators_count_their_queries_and_answer_as_world(rng):
    world = World(make_map([((-2.0, -2.0, -10.0), (2.0, 2.0, 10.0))]))
    checker, motion = StateValidityChecker(world), MotionValidator(world)
    points = rng.uniform(-9.0, 9.0, size=(200, 3))
    assert [checker.is_valid(p) for p in points] == world.points_free(points).tolist()
    assert [motion.check_motion(a, b) for a, b in zip(points[:-1], points[1:], strict=True)] == (
        world.segments_free(points[:-1], points[1:]).tolist()
    )
    assert (checker.checks, motion.checks) == (200, 199)
