"""check_endpoint's one-line verdicts, and WorldMap.support_height_m (the surface the vehicle lands on)."""

import numpy as np
import pytest

from sim.errors import UserError
from sim.world import World, check_endpoint, parse_map

pytestmark = pytest.mark.unit

MAP = parse_map(
    "boundary 0 0 0 10 10 6\n"
    "block 4 4 0 6 6 2 255 0 0\n"
    "block 4.5 4.5 2 5.5 5.5 3 0 255 0\n"
    "block 0 8 4 10 9 6 0 0 255\n",
    "test.txt",
)
WORLD = World(MAP)


def error_for(point, role="start"):
    with pytest.raises(UserError) as caught:
        check_endpoint(WORLD, point, role)
    message = str(caught.value)
    assert "\n" not in message
    return message


def test_a_free_point_passes():
    check_endpoint(WORLD, (2.0, 2.0, 3.0))
    check_endpoint(WORLD, np.array([8.0, 2.0, 1.0]), "goal")


def test_outside_and_on_the_boundary_are_reported_as_such():
    assert error_for((11.0, 2.0, 3.0), "goal") == (
        "goal (11, 2, 3) is outside the map boundary [0, 0, 0]-[10, 10, 6] (beyond xmax = 10): move it inside"
    )
    assert "is on the map boundary (zmin = 0)" in error_for((2.0, 2.0, 0.0))


def test_too_near_a_wall_names_the_wall_and_the_margin():
    message = error_for((2.0, 2.0, 0.5))
    assert "0.5 m from the boundary wall zmin = 0" in message
    assert "more than 0.75 m" in message and "--margin" in message


def test_inside_an_obstacle_names_its_line():
    assert (
        error_for((5.0, 5.0, 1.0))
        == "start (5, 5, 1) is inside the obstacle on test.txt:2 [4, 4, 0]-[6, 6, 2] (clearance 0 m): move it"
    )


def test_inside_the_margin_gives_clearance_and_hint():
    message = error_for((6.3, 5.0, 1.0), "goal")
    assert message.startswith("goal (6.3, 5, 1) has clearance 0.3 m to the obstacle on test.txt:2 [4, 4, 0]-[6, 6, 2]")
    assert "--margin" in message
    check_endpoint(World(MAP, margin_m=0.1), (6.3, 5.0, 1.0), "goal")


def test_the_nearest_of_several_close_obstacles_is_named():
    assert "test.txt:3" in error_for((5.0, 5.0, 3.2))


def test_non_finite_point_is_refused():
    assert "not three finite numbers" in error_for((1.0, float("nan"), 2.0))


@pytest.mark.parametrize(
    "query, height",
    [
        ((2.0, 2.0, 3.0), 0.0),  # open floor
        ((5.0, 5.0, 5.0), 3.0),  # the small block on top of the big one
        ((4.2, 4.2, 5.0), 2.0),  # over the big block only
        ((5.0, 5.0, 2.5), 2.0),  # below the small block's top
        ((5.0, 5.0, 2.0), 2.0),  # exactly on a top face
        ((5.0, 8.5, 3.0), 0.0),  # under the overhanging beam
        ((5.0, 8.5, 6.0), 6.0),
    ],
)
def test_support_height_under_a_point(query, height):
    assert MAP.support_height_m(*query) == height


def test_support_height_uses_the_footprint():
    assert MAP.support_height_m(3.9, 3.9, 5.0) == 0.0
    assert MAP.support_height_m(3.9, 3.9, 5.0, half_x_m=0.15, half_y_m=0.15) == 2.0
    assert MAP.support_height_m(6.0, 5.0, 5.0) == 2.0  # the footprint's edge on the block's edge
