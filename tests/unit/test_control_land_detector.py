"""The land detector alone: the trigger time, takeoff clearing it at once, and the movement thresholds."""

import pytest

from autopilot.land_detector import LandDetector
from autopilot.params import ParamStore
from sim.quadrotor import QuadState, load_vehicle

pytestmark = pytest.mark.unit

TELLO = load_vehicle("tello")


def state(vel_ned_mps=(0.0, 0.0, 0.0), rate_frd_radps=(0.0, 0.0, 0.0)) -> QuadState:
    return QuadState(0, (0.0, 0.0, -0.25), vel_ned_mps, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), rate_frd_radps,
                     (0.0, 0.0, 0.0, 0.0))


def airborne_detector(store: ParamStore | None = None) -> LandDetector:
    detector = LandDetector(store or ParamStore.default(), TELLO)
    detector.reset(landed=False)
    return detector


def test_landed_only_after_the_trigger_time_at_rest_with_low_thrust():
    detector = airborne_detector()
    still = state()
    first = detector.update(still, 0.1, 0.0, 0)
    assert first.ground_contact and first.maybe_landed and not first.landed
    assert not detector.update(still, 0.1, 0.0, 999_999).landed
    assert detector.update(still, 0.1, 0.0, 1_000_000).landed


def test_hovering_still_is_not_ground_contact_but_a_stalled_descent_is():
    detector = airborne_detector()
    assert not detector.update(state(), TELLO.hover_cmd, 0.0, 0).ground_contact
    assert detector.update(state(), TELLO.hover_cmd, 0.5, 0).ground_contact


def test_a_slow_commanded_descent_while_hovering_is_not_a_landing():
    """A trajectory's gentle down velocity (below 1.1 LNDMC_Z_VEL_MAX) must never disarm a flying vehicle."""
    detector = airborne_detector()
    slow_sink = state(vel_ned_mps=(0.3, 0.0, 0.05))
    for now_us in range(0, 3_000_000, 10_000):
        assert not detector.update(slow_sink, TELLO.hover_cmd, 0.05, now_us).ground_contact


@pytest.mark.parametrize("moving", [
    state(vel_ned_mps=(0.0, 0.0, -0.7)),  # beyond 2.5 LNDMC_Z_VEL_MAX
    state(vel_ned_mps=(2.0, 0.0, 0.0)),
    state(rate_frd_radps=(0.0, 1.0, 0.0)),
])
def test_movement_breaks_landed_at_once(moving):
    detector = LandDetector(ParamStore.default(), TELLO)
    assert detector.state.landed
    assert not detector.update(moving, 0.1, 0.0, 0).landed


def test_a_landed_vehicle_stays_landed_through_the_estimates_vertical_velocity_noise():
    """At rest the estimate's vertical velocity wanders by a few tenths of a m/s; landing still needs the
    threshold itself."""
    detector = LandDetector(ParamStore.default(), TELLO)
    for now_us, vd in enumerate((0.4, -0.4, 0.5, -0.5)):
        assert detector.update(state(vel_ned_mps=(0.0, 0.0, vd)), 0.1, 0.0, now_us * 20_000).landed
    detector.reset(landed=False)
    assert not detector.update(state(vel_ned_mps=(0.0, 0.0, 0.4)), 0.1, 0.0, 0).ground_contact


def test_the_trigger_time_is_a_live_parameter():
    store = ParamStore.default()
    detector = airborne_detector(store)
    store.set("LNDMC_TRIG_TIME", 0.2)
    detector.update(state(), 0.1, 0.0, 0)
    assert detector.update(state(), 0.1, 0.0, 200_000).landed
