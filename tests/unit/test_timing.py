"""Timing: trapezoid and triangle profiles, chain-rule derivatives, limits at every sample, rest at both ends."""

import numpy as np
import pytest

from gcs.trajectory.bspline import fit_spline
from gcs.trajectory.sampling import MAX_SAMPLE_SPACING_S, time_trajectory
from gcs.trajectory.timing import GridProfile, TrapezoidProfile, arc_grid_m, time_scale

pytestmark = pytest.mark.unit

WAYPOINTS = np.array(
    [[0.0, 0.0, 1.0], [3.0, 1.0, 1.5], [4.0, 4.0, 2.0], [7.0, 4.5, 1.0], [9.0, 1.0, 1.2], [12.0, 2.0, 1.0]]
)


def test_trapezoid_reaches_cruise_and_covers_the_length() -> None:
    profile = TrapezoidProfile.fastest(10.0, vmax_mps=2.0, amax_mps2=1.0)
    assert profile.cruise_mps == 2.0 and profile.duration_s == pytest.approx(10.0 / 2.0 + 2.0)
    s, v, a = profile.evaluate(np.linspace(0.0, profile.duration_s, 2001))
    assert s[0] == 0.0 and s[-1] == pytest.approx(10.0) and v[0] == 0.0 and v[-1] == pytest.approx(0.0)
    assert np.all(np.diff(s) >= 0.0) and v.max() == pytest.approx(2.0) and np.abs(a).max() == 1.0


def test_short_path_gives_a_triangle() -> None:
    profile = TrapezoidProfile.fastest(1.0, vmax_mps=2.0, amax_mps2=1.0)
    assert profile.cruise_mps == pytest.approx(1.0)  # sqrt(L a) < vmax
    assert profile.duration_s == pytest.approx(2.0)
    s, _, _ = profile.evaluate(np.array([1.0, 2.0]))
    np.testing.assert_allclose(s, [0.5, 1.0])


def test_grid_profile_without_speed_limits_is_the_trapezoid() -> None:
    s_m = arc_grid_m(10.0)
    grid = GridProfile.under_limits(s_m, np.full(len(s_m), 2.0), 1.0)
    assert grid.duration_s == pytest.approx(TrapezoidProfile.fastest(10.0, 2.0, 1.0).duration_s, rel=1e-3)
    s, v, _ = grid.evaluate(np.linspace(0.0, grid.duration_s, 500))
    assert s[-1] == pytest.approx(10.0) and v.max() <= 2.0 + 1e-12


def test_time_scale_is_one_within_limits_and_fits_otherwise() -> None:
    assert time_scale(1.0, 0.5, 2.0, 1.0) == 1.0
    assert time_scale(4.0, 0.5, 2.0, 1.0) == 2.0
    assert time_scale(1.0, 4.0, 2.0, 1.0) == 2.0


@pytest.mark.parametrize("curvature_limited", [False, True])
@pytest.mark.parametrize(("vmax", "amax"), [(2.0, 1.0), (3.0, 0.5)])
def test_limits_hold_at_every_sample_and_it_starts_and_ends_at_rest(
    curvature_limited: bool, vmax: float, amax: float
) -> None:
    spline = fit_spline(WAYPOINTS)
    trajectory = time_trajectory(spline, vmax, amax, curvature_limited)
    assert np.diff(trajectory.t_s).max() <= MAX_SAMPLE_SPACING_S + 1e-12
    assert np.linalg.norm(trajectory.vel_enu_mps, axis=1).max() <= vmax
    assert np.linalg.norm(trajectory.acc_enu_mps2, axis=1).max() <= amax
    np.testing.assert_allclose(trajectory.pos_enu_m[[0, -1]], WAYPOINTS[[0, -1]], atol=1e-9)
    np.testing.assert_allclose(trajectory.vel_enu_mps[[0, -1]], 0.0, atol=1e-9)
    assert trajectory.length_m == pytest.approx(spline.length_m, rel=1e-3)


def test_velocity_and_acceleration_are_the_derivatives_of_position() -> None:
    trajectory = time_trajectory(fit_spline(WAYPOINTS), 2.0, 1.0, curvature_limited=True)
    t, pos, vel = trajectory.t_s, trajectory.pos_enu_m, trajectory.vel_enu_mps
    mid_vel = np.diff(pos, axis=0) / np.diff(t)[:, None]
    np.testing.assert_allclose(mid_vel, 0.5 * (vel[1:] + vel[:-1]), atol=5e-3)
    speed_change = np.diff(vel, axis=0) / np.diff(t)[:, None]
    acc_mid = 0.5 * (trajectory.acc_enu_mps2[1:] + trajectory.acc_enu_mps2[:-1])
    assert np.median(np.linalg.norm(speed_change - acc_mid, axis=1)) < 2e-2


def test_curvature_limited_timing_is_faster_than_uniform_scaling() -> None:
    spline = fit_spline(WAYPOINTS)
    uniform = time_trajectory(spline, 2.0, 1.0, curvature_limited=False)
    curved = time_trajectory(spline, 2.0, 1.0, curvature_limited=True)
    assert curved.duration_s < uniform.duration_s
