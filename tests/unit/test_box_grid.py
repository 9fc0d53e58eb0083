"""The planner's grid of nearby boxes answers every point and segment query exactly as World does."""

import numpy as np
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


def test_long_segments_through_many_boxes_answer_as_world(rng):
    """A lattice of 324 pillars: long segments span more cells than the grid walks (and than it loops
    over boxes), middling ones more cells than it walks but fewer than the boxes, short ones a few cells."""
    pillars = [((x, y, -10.0), (x + 0.3, y + 0.3, 2.0 + x / 10)) for x in range(-9, 9) for y in range(-9, 9)]
    world = World(make_map(pillars), margin_m=0.1)
    grid = BoxGrid(world)
    starts = rng.uniform(-9.5, 9.5, size=(600, 3))
    ends = starts + rng.normal(0.0, 1.0, size=(600, 3)) * np.repeat([[8.0], [3.0], [0.5]], 200, axis=0)
    for a, b in zip(starts, ends, strict=True):
        assert grid.segment_free(tuple(a), tuple(b)) == world.segment_free(a, b)


def test_a_chains_free_prefix_ends_at_its_first_blocked_step_and_counts_only_the_steps_it_checked(rng):
    """RRT-Connect's chain: the segments before the first blocked one are free, as World answers them; the
    blocked one and those after it are not checked."""
    world = World(make_map([((-2.0, -2.0, -10.0), (2.0, 2.0, 10.0)), ((4.0, -9.0, -10.0), (4.5, 9.0, 3.0))]))
    for _ in range(200):
        points = rng.uniform(-9.0, 9.0, size=3) + np.cumsum(rng.normal(0.0, 1.5, size=(int(rng.integers(2, 12)), 3)),
                                                          axis=0)
        free = world.segments_free(points[:-1], points[1:])
        expected = int(np.argmin(free)) if not free.all() else len(free)
        motion = MotionValidator(world)
        assert motion.free_prefix(points) == expected
        assert motion.checks == min(expected + 1, len(free))
