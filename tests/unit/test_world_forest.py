"""The seeded forest generator and its tools/make_forest.py command line."""

import itertools

import numpy as np
import pytest

from sim.errors import UserError
from sim.world import parse_map
from sim.world.forest import TRUNK_RGB, ForestSpec, forest_map_text, place_trees

pytestmark = pytest.mark.unit



def test_trunks_keep_the_gap_from_each_other_and_the_walls():
    spec = ForestSpec(size_m=(40.0, 30.0, 8.0), trees=80, min_gap_m=1.5)
    world_map = parse_map(forest_map_text(spec, np.random.default_rng(4)))
    trunks = [b.box for b in world_map.blocks if b.rgb == TRUNK_RGB]
    assert len(trunks) == 80
    for a, b in itertools.combinations(trunks, 2):
        gaps = np.maximum(a.min_m - b.max_m, b.min_m - a.max_m)[:2]
        assert gaps.max() >= 1.5 - 1e-3  # positions are written to the millimetre
    for trunk in trunks:
        assert min(trunk.min_m[:2].min(), (world_map.boundary.max_m - trunk.max_m)[:2].min()) >= 1.5 - 1e-3


def test_start_and_goal_are_written_in():
    spec = ForestSpec(trees=5, start_enu_m=(3.0, 4.0, 1.8), goal_enu_m=(27.0, 12.0, 2.0))
    world_map = parse_map(forest_map_text(spec, np.random.default_rng(0), header="a test\nforest"))
    np.testing.assert_array_equal(world_map.start_enu_m, (3.0, 4.0, 1.8))
    np.testing.assert_array_equal(world_map.goal_enu_m, (27.0, 12.0, 2.0))


def test_an_overfull_forest_is_a_user_error():
    with pytest.raises(UserError, match=r"only \d+ of 400 trees fit"):
        place_trees(ForestSpec(trees=400), np.random.default_rng(0))
