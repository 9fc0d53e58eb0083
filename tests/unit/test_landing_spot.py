"""Where an interrupted flight comes down: a free descent, never beside a wall or over a window sill."""

import numpy as np
import pytest

from gcs.flight.landing_spot import descent_is_free, landing_spot
from gcs.planning import PlanOptions, plan_flight
from sim.world import World, load_map
from tests.conftest import SHIPPED_MAPS_DIR

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def window():
    world_map = load_map(SHIPPED_MAPS_DIR / "window.txt")
    plan = plan_flight(world_map, world_map.start_enu_m, world_map.goal_enu_m, PlanOptions(seed=0))
    return World(world_map), plan.trajectory.pos_enu_m


def test_in_the_open_the_vehicle_comes_down_where_it_is(window) -> None:
    world, trajectory = window
    here = np.array([6.0, 2.0, 1.8])
    assert descent_is_free(world, here)
    np.testing.assert_array_equal(landing_spot(world, here, trajectory), here)


def test_in_front_of_the_window_sill_it_goes_back_along_the_flown_trajectory(window) -> None:
    world, trajectory = window
    # Where a Ctrl-C once left the vehicle: 0.15 m (its half-width) from the wall below the window.
    beside_the_wall = np.array([6.33, 5.85, 2.75])
    assert not descent_is_free(world, beside_the_wall)
    spot = landing_spot(world, beside_the_wall, trajectory)
    assert spot is not None and descent_is_free(world, spot)
    assert spot[1] < beside_the_wall[1] and World(world.world_map, 0.0).segment_free(beside_the_wall, spot)
    assert np.min(np.linalg.norm(trajectory - spot, axis=1)) == 0.0  # a trajectory sample, flown already


def test_in_the_window_itself_the_descent_onto_the_sill_is_not_taken(window) -> None:
    world, trajectory = window
    assert not descent_is_free(world, np.array([6.0, 6.25, 3.2]))


def test_over_the_floor_slab_the_descent_ends_on_its_top(window) -> None:
    world, _ = window
    # The slab (y 16-20, top z 1) carries a low wall at y 16-17; behind it the slab's top is free ground.
    assert descent_is_free(world, np.array([6.0, 18.0, 3.0]))
    assert not descent_is_free(world, np.array([6.0, 16.5, 4.9]))
