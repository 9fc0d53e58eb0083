"""Path simplification: shortcuts keep the path free, never lengthen it, and keep its ends."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs.planner.config import PlannerConfig
from gcs.planner.rrt_star import path_length_m
from gcs.planner.simplify import reduce_vertices, shortcut, tighten
from gcs.planner.validity import MotionValidator
from gcs.trajectory.repair import densify
from sim.world import World, load_map
from tests.conftest import SHIPPED_MAPS_DIR
from tests.unit.test_rrt_star import solve

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def forest() -> tuple[World, np.ndarray]:
    world = World(load_map(SHIPPED_MAPS_DIR / "forest.txt"), margin_m=0.5)
    config = dataclasses.replace(PlannerConfig.paper(26.0), max_iterations=400)
    start, goal = world.world_map.start_enu_m, world.world_map.goal_enu_m
    result = solve(world, start, goal, config, seed=0)
    assert result.path_enu_m is not None
    return world, result.path_enu_m


def test_reduce_vertices_joins_collinear_points() -> None:
    world = World(load_map(SHIPPED_MAPS_DIR / "open.txt"), margin_m=0.5)
    line = np.linspace([30.0, 5.0, 4.0], [45.0, 30.0, 4.0], 9)
    reduced = reduce_vertices(line, MotionValidator(world))
    np.testing.assert_array_equal(reduced, line[[0, -1]])


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), continuous=st.booleans())
def test_shortcut_never_lengthens_and_stays_free(forest, seed: int, continuous: bool) -> None:
    world, path = forest
    motion = MotionValidator(world)
    short = shortcut(path, motion, np.random.default_rng(seed), iterations=60, continuous=continuous)
    assert path_length_m(short) <= path_length_m(path) + 1e-9
    assert world.segments_free(short[:-1], short[1:]).all()
    np.testing.assert_array_equal(short[[0, -1]], path[[0, -1]])


def test_reduction_then_shortcuts_shorten_a_raw_rrt_path(forest) -> None:
    world, path = forest
    motion = MotionValidator(world)
    reduced = reduce_vertices(path, motion)
    assert len(reduced) < len(path) and path_length_m(reduced) < path_length_m(path)
    assert world.segments_free(reduced[:-1], reduced[1:]).all()
    short = shortcut(reduced, motion, np.random.default_rng(0), iterations=200, continuous=True)
    assert path_length_m(short) <= path_length_m(reduced)


def test_pulling_taut_shortens_without_leaving_free_space(forest) -> None:
    world, path = forest
    motion = MotionValidator(world)
    dense = densify(path, 0.25)
    taut = tighten(dense, motion, rounds=20)
    assert path_length_m(taut) < path_length_m(dense) - 0.1
    assert world.segments_free(taut[:-1], taut[1:]).all()
    np.testing.assert_array_equal(taut[[0, -1]], path[[0, -1]])
