"""The cascade flown on the estimator, with noisy sensors, in wind: the issue's tracking targets on the tello."""

import pytest

from autopilot.params import ParamStore
from sim.quadrotor import load_vehicle
from tools.closed_loop import figure_eight, track
from tools.world_in_the_loop import WorldInTheLoop

pytestmark = pytest.mark.unit


def fly(seed: int, wind_mps: float):
    vehicle = load_vehicle("tello")
    reference = figure_eight()
    observer = WorldInTheLoop(vehicle, reference.setpoint(0.0).pos_ned_m, seed, wind_mps, 270.0, 1.0)
    return track(reference, vehicle, ParamStore.default(vehicle), None, observer=observer), observer


def test_the_tello_tracks_the_figure_eight_in_3_mps_wind_on_its_estimate():
    result, observer = fly(2, 3.0)
    assert not result.crashed
    assert result.rms_error_m <= 0.15 and result.max_error_m <= 0.40
    assert observer.rms_error_m <= 0.3
    status = observer.estimation.status()
    assert status.gps_pos_rejected == 0 and not status.dead_reckoning
    assert observer.estimation.wind.steady_ned_mps == pytest.approx((0.0, 3.0, 0.0), abs=1e-12)  # from the west


def test_the_same_seed_flies_the_same_flight_and_the_wind_changes_it():
    (a, _), (b, _), (calm, _) = fly(3, 3.0), fly(3, 3.0), fly(3, 0.0)
    assert (a.rms_error_m, a.max_error_m) == (b.rms_error_m, b.max_error_m)
    assert (calm.rms_error_m, calm.max_error_m) != (a.rms_error_m, a.max_error_m)
