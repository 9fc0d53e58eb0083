"""The quintic B-spline: interpolation, end tangents, arc length; corner-cut repair on a crafted case."""

import numpy as np
import pytest

from gcs.trajectory.bspline import fit_spline
from gcs.trajectory.repair import densify, free_spline, insert_waypoints
from sim.errors import UserError
from sim.world import Block, Box, World, WorldMap

pytestmark = pytest.mark.unit

ZIGZAG = np.array(
    [[0.0, 0.0, 1.0], [3.0, 1.0, 1.5], [4.0, 4.0, 2.0], [7.0, 4.5, 1.0], [9.0, 1.0, 1.2], [12.0, 2.0, 1.0]]
)


def unit_box_world() -> World:
    """One unit box at the origin, no margin and a point vehicle: inflated box = raw box."""
    block = Block(Box(np.zeros(3), np.ones(3)), (255, 0, 0), 1)
    return World(WorldMap(boundary=Box(np.full(3, -5.0), np.full(3, 5.0)), blocks=(block,)), 0.0, (0.0, 0.0, 0.0))


def test_spline_is_quintic_and_interpolates_every_waypoint() -> None:
    spline = fit_spline(ZIGZAG)
    assert spline.curve.k == 5
    np.testing.assert_allclose(spline.curve(spline.knots_u_m), ZIGZAG, atol=1e-9)


def test_ends_leave_along_the_first_and_last_segments() -> None:
    spline = fit_spline(ZIGZAG)
    start_dir = spline.curve(0.0, 1)
    end_dir = spline.curve(spline.knots_u_m[-1], 1)
    np.testing.assert_allclose(
        start_dir / np.linalg.norm(start_dir), (ZIGZAG[1] - ZIGZAG[0]) / np.linalg.norm(ZIGZAG[1] - ZIGZAG[0])
    )
    np.testing.assert_allclose(
        end_dir / np.linalg.norm(end_dir), (ZIGZAG[-1] - ZIGZAG[-2]) / np.linalg.norm(ZIGZAG[-1] - ZIGZAG[-2])
    )


def test_two_waypoints_give_the_straight_segment() -> None:
    spline = fit_spline(np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0]]))
    assert spline.length_m == pytest.approx(5.0, rel=1e-9)
    u_m, points = spline.points_every(0.05)
    np.testing.assert_allclose(points, np.linspace([0, 0, 0], [3, 4, 0], len(points)), atol=1e-9)
    np.testing.assert_allclose(spline.u_at_arc_length(np.array([2.5])), [2.5], atol=1e-6)


def test_arc_length_samples_are_evenly_spaced() -> None:
    spline = fit_spline(ZIGZAG)
    _, points = spline.points_every(0.05)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert steps.max() <= 0.05 + 1e-6 and steps.min() > 0.045


def test_repeated_waypoints_are_refused() -> None:
    with pytest.raises(ValueError):
        fit_spline(np.array([[0.0, 0, 0], [0.0, 0, 0], [1.0, 0, 0]]))


def test_corner_cut_is_repaired_by_inserting_waypoints() -> None:
    world = unit_box_world()
    waypoints = np.array([[-2.0, 0.6, 0.5], [1.8, 1.5, 0.5], [1.8, 2.6, 0.5]])  # free polyline past the box's top
    assert world.segments_free(waypoints[:-1], waypoints[1:]).all()
    _, plain = fit_spline(waypoints).points_every(0.05)
    assert not world.points_free(plain).all()  # the plain spline swings into the box
    checked = free_spline(waypoints, world)
    assert checked.repair_rounds >= 1 and len(checked.spline.waypoints_enu_m) > len(waypoints)
    _, repaired = checked.spline.points_every(0.01)
    assert world.points_free(repaired).all()
    assert checked.min_clearance_m > 0.0


def test_unrepairable_cut_raises_a_user_error() -> None:
    world = unit_box_world()
    through_box = np.array([[-2.0, 0.5, 0.5], [3.0, 0.5, 0.5]])  # not a free polyline: no repair can help
    with pytest.raises(UserError, match="cuts into an inflated obstacle"):
        free_spline(through_box, world)


def test_densify_and_insert_keep_the_polyline() -> None:
    dense = densify(ZIGZAG, 0.5)
    assert np.linalg.norm(np.diff(dense, axis=0), axis=1).max() <= 0.5 + 1e-12
    inserted = insert_waypoints(ZIGZAG, np.array([2]))
    assert len(inserted) == len(ZIGZAG) + 2 * 3  # segment 2 and its neighbours split at thirds
    for path in (dense, inserted):
        length = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
        assert length == pytest.approx(np.linalg.norm(np.diff(ZIGZAG, axis=0), axis=1).sum())
