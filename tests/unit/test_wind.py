"""Wind: ArduPilot's direction convention, the gusts' statistics over a long seeded run, bad input."""

import math

import numpy as np
import pytest

from sim.environment import TURB_MAX_MPS, Wind, steady_wind_ned_mps
from sim.environment.wind import VERTICAL_LENGTH_RATIO, VERTICAL_SIGMA_RATIO

pytestmark = pytest.mark.unit

DT_S = 0.002


def gusts(seed: int, steps: int, sigma: float = 1.5, length_m: float = 20.0, speed: float = 4.0) -> np.ndarray:
    wind = Wind(np.random.default_rng(seed))
    wind.set_steady(speed, 0.0)
    wind.set_turbulence(sigma, length_m)
    out = np.empty((steps, 3))
    for i in range(steps):
        wind.update(DT_S)
        out[i] = wind.gust_ned_mps
    return out


@pytest.mark.parametrize(("from_deg", "expected"), [(0.0, (-1.0, 0.0, 0.0)), (90.0, (0.0, -1.0, 0.0)),
                                                    (180.0, (1.0, 0.0, 0.0)), (270.0, (0.0, 1.0, 0.0))])
def test_direction_is_where_the_wind_comes_from(from_deg, expected):
    assert steady_wind_ned_mps(2.0, from_deg) == pytest.approx(tuple(2.0 * e for e in expected), abs=1e-12)


def test_dir_z_90_is_a_pure_updraft():
    assert steady_wind_ned_mps(3.0, 123.0, 90.0) == pytest.approx((0.0, 0.0, -3.0), abs=1e-12)
    n, e, d = steady_wind_ned_mps(2.0, 180.0, 30.0)
    assert (n, e, d) == pytest.approx((2.0 * math.cos(math.radians(30)), 0.0, -1.0), abs=1e-12)


def test_gust_mean_variance_and_correlation_match_the_parameters():
    sigma, length_m, speed = 1.5, 20.0, 4.0
    tau_s = length_m / speed
    g = gusts(7, 600_000, sigma, length_m, speed)[20_000:]  # 1160 s of 5 s gusts: ~230 correlation times
    for axis, (s, t) in enumerate([(sigma, tau_s), (sigma, tau_s),
                                   (sigma * VERTICAL_SIGMA_RATIO, tau_s * VERTICAL_LENGTH_RATIO)]):
        x = g[:, axis]
        # The standard error of the mean of a Gauss-Markov run is s sqrt(2 tau / T).
        assert abs(x.mean()) < 4.0 * s * math.sqrt(2.0 * t / (len(x) * DT_S))
        assert x.std() == pytest.approx(s, rel=0.08)
        lag = round(t / DT_S)
        rho = np.corrcoef(x[:-lag], x[lag:])[0, 1]
        assert rho == pytest.approx(math.exp(-1.0), abs=0.06)
    # Independent axes: the sample correlation's spread is about sqrt(2 tau / T) too.
    assert abs(np.corrcoef(g[:, 0], g[:, 1])[0, 1]) < 4.0 * math.sqrt(2.0 * tau_s / (len(g) * DT_S))


def test_the_same_seed_gives_the_same_gusts_and_another_seed_others():
    a, b, c = gusts(3, 3000), gusts(3, 3000), gusts(4, 3000)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_no_turbulence_leaves_the_steady_wind():
    wind = Wind(np.random.default_rng(0))
    wind.set_steady(5.0, 270.0)
    for _ in range(100):
        wind.update(DT_S)
    assert wind.velocity_ned_mps == pytest.approx((0.0, 5.0, 0.0), abs=1e-12)


def test_reset_calms_the_gusts():
    wind = Wind(np.random.default_rng(0))
    wind.set_turbulence(2.0)
    for _ in range(100):
        wind.update(DT_S)
    assert wind.gust_ned_mps != (0.0, 0.0, 0.0)
    wind.reset()
    assert wind.gust_ned_mps == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("speed", [-1.0, math.nan, math.inf, 51.0])
def test_a_negative_or_non_finite_speed_is_refused_and_changes_nothing(speed):
    wind = Wind(np.random.default_rng(0))
    wind.set_steady(3.0, 90.0)
    with pytest.raises(ValueError, match="wind speed"):
        wind.set_steady(speed, 0.0)
    assert wind.steady_ned_mps == pytest.approx((0.0, -3.0, 0.0), abs=1e-12)


@pytest.mark.parametrize("sigma", [-0.1, math.nan, TURB_MAX_MPS + 0.1])
def test_turbulence_out_of_range_is_refused(sigma):
    wind = Wind(np.random.default_rng(0))
    with pytest.raises(ValueError, match="turbulence"):
        wind.set_turbulence(sigma)
    assert wind.sigma_mps == 0.0


def test_bad_correlation_length_and_direction_are_refused():
    wind = Wind(np.random.default_rng(0))
    with pytest.raises(ValueError, match="correlation length"):
        wind.set_turbulence(1.0, 0.0)
    with pytest.raises(ValueError, match="direction"):
        wind.set_steady(1.0, math.nan)
    with pytest.raises(ValueError, match="vertical direction"):
        wind.set_steady(1.0, 0.0, 91.0)
