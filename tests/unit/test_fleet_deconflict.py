"""Prioritised planning in time: a later vehicle's start delay keeps it clear of earlier ones at every instant."""

import numpy as np
import pytest

from gcs.fleet.deconflict import DELAY_STEP_S, TimedTrajectory, closest_approach_m, delayed, start_delay_s
from gcs.trajectory.types import Trajectory
from sim.errors import UserError

pytestmark = pytest.mark.unit

SPEED_MPS = 2.0
SEPARATION_M = 1.5


def straight(a, b) -> Trajectory:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    duration_s = float(np.linalg.norm(b - a)) / SPEED_MPS
    t_s = np.arange(0.0, duration_s + 1e-9, 0.02)
    pos = a + np.outer(t_s / duration_s, b - a)
    vel = np.tile((b - a) / duration_s, (len(t_s), 1))
    return Trajectory(t_s, pos, vel, np.zeros_like(pos))


def test_crossing_vehicles_collide_together_and_a_delay_separates_them():
    first = TimedTrajectory(straight((0, 0, 2), (10, 10, 2)), 0.0)
    second = straight((0, 10, 2), (10, 0, 2))
    assert closest_approach_m(first, TimedTrajectory(second, 0.0)) < 0.1  # they meet in the middle
    delay_s = start_delay_s(second, [first], SEPARATION_M)
    assert delay_s > 0 and delay_s % DELAY_STEP_S == 0
    assert closest_approach_m(first, TimedTrajectory(second, delay_s)) >= SEPARATION_M
    assert closest_approach_m(first, TimedTrajectory(second, delay_s - DELAY_STEP_S)) < SEPARATION_M  # the least


def test_vehicles_clear_of_each_other_start_together():
    first = TimedTrajectory(straight((0, 0, 2), (10, 0, 2)), 0.0)
    assert start_delay_s(straight((0, 5, 2), (10, 5, 2)), [first], SEPARATION_M) == 0.0


def test_a_goal_on_another_vehicles_path_cannot_be_waited_out():
    first = TimedTrajectory(straight((0, 0, 2), (5, 5, 2)), 0.0)  # rests at (5, 5) on the second's path
    with pytest.raises(UserError, match=r"no start delay up to 10 s keeps vehicle 1 1.50 m from vehicle\(s\) 0"):
        start_delay_s(straight((0, 10, 2), (10, 0, 2)), [first], SEPARATION_M, max_delay_s=10.0)


def test_a_delayed_trajectory_rests_at_its_start_then_flies_the_same_samples():
    trajectory = straight((0, 0, 2), (4, 0, 2))
    late = delayed(trajectory, 1.0)
    assert late.duration_s == pytest.approx(trajectory.duration_s + 1.0)
    rest = late.t_s < 1.0
    np.testing.assert_array_equal(late.pos_enu_m[rest], np.repeat(trajectory.pos_enu_m[:1], rest.sum(), axis=0))
    np.testing.assert_array_equal(late.pos_enu_m[~rest], trajectory.pos_enu_m)
    assert np.all(np.diff(late.t_s) > 0) and np.all(np.diff(late.t_s) <= 0.02 + 1e-12)
    np.testing.assert_allclose(TimedTrajectory(late, 0.0).positions_enu_m(np.array([0.5, 2.0])),
                               TimedTrajectory(trajectory, 1.0).positions_enu_m(np.array([0.5, 2.0])))
