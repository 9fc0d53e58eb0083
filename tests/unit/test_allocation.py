"""The mixer: exact when unsaturated; when saturated, a roll/pitch reserve, then thrust, then the rest
of roll/pitch, then yaw."""

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from autopilot.control.allocation import RESERVED_SPREAD, ControlAllocator
from sim.quadrotor import load_vehicle

pytestmark = pytest.mark.unit

TELLO = load_vehicle("tello")


def produced(vehicle, u):
    """(collective, roll, pitch, yaw) in the allocator's normalised units, from the geometry."""
    roll_levers = [-y for _, y in vehicle.rotor_pos_frd_m]
    pitch_levers = [x for x, _ in vehicle.rotor_pos_frd_m]
    return (sum(u) / 4.0,
            _moment(roll_levers, u) / sum(abs(lever) for lever in roll_levers),
            _moment(pitch_levers, u) / sum(abs(lever) for lever in pitch_levers),
            _moment(vehicle.rotor_yaw_sign, u) / 4.0)


def _moment(levers, u):
    return sum(lever * c for lever, c in zip(levers, u, strict=True))


def test_tello_mixer_is_the_course_mixer():
    t, tx, ty, tz = 0.5, 0.05, -0.03, 0.02
    u = ControlAllocator(TELLO).allocate(t, (tx, ty, tz))
    course = (t - tx + ty + tz, t + tx - ty + tz, t + tx + ty - tz, t - tx - ty - tz)
    assert u == pytest.approx(course)


@pytest.mark.parametrize("preset", ["tello", "x500"])
@given(thrust=st.floats(0.3, 0.7), roll=st.floats(-0.1, 0.1), pitch=st.floats(-0.1, 0.1), yaw=st.floats(-0.1, 0.1))
@example(thrust=0.3, roll=0.1, pitch=0.1, yaw=0.1)  # one rotor exactly at 0: on the limit, not past it
def test_unsaturated_commands_reproduce_the_commanded_thrust_and_torques(preset, thrust, roll, pitch, yaw):
    vehicle = load_vehicle(preset)
    allocator = ControlAllocator(vehicle)
    u = allocator.allocate(thrust, (roll, pitch, yaw))
    assert produced(vehicle, u) == pytest.approx((thrust, roll, pitch, yaw), abs=1e-12)
    assert allocator.saturation == (0.0, 0.0, 0.0)


@given(thrust=st.floats(-1.0, 2.0), roll=st.floats(-3.0, 3.0), pitch=st.floats(-3.0, 3.0), yaw=st.floats(-3.0, 3.0))
def test_commands_always_stay_within_0_and_1(thrust, roll, pitch, yaw):
    u = ControlAllocator(TELLO).allocate(thrust, (roll, pitch, yaw))
    assert all(0.0 <= c <= 1.0 for c in u)


def test_yaw_gives_way_first_when_saturated():
    allocator = ControlAllocator(TELLO)
    u = allocator.allocate(0.8, (0.1, 0.0, 0.3))
    thrust, roll, pitch, yaw = produced(TELLO, u)
    assert (thrust, roll, pitch) == pytest.approx((0.8, 0.1, 0.0))
    assert 0.0 < yaw < 0.3
    assert max(u) == pytest.approx(1.0)
    assert allocator.saturation == (0.0, 0.0, 1.0)


def test_roll_and_pitch_beyond_authority_keep_their_direction_and_a_reserve_before_the_collective():
    allocator = ControlAllocator(TELLO)
    u = allocator.allocate(0.9, (0.8, 0.4, 0.2))
    thrust, roll, pitch, yaw = produced(TELLO, u)
    assert roll / pitch == pytest.approx(2.0)  # direction of the torque kept
    assert max(u) - min(u) >= RESERVED_SPREAD - 1e-12
    assert thrust == pytest.approx(1.0 - RESERVED_SPREAD / 2.0)  # the collective gave way only for the reserve
    assert allocator.saturation[:2] == (1.0, 1.0)


@pytest.mark.parametrize("thrust", [0.6, 0.8, 1.0])
def test_a_saturating_torque_does_not_pin_the_collective_at_mid_range(thrust):
    # A tilted vehicle asking for more thrust while its rate loop saturates must get it, or it sinks.
    u = ControlAllocator(TELLO).allocate(thrust, (3.0, 0.0, 0.0))
    assert produced(TELLO, u)[0] == pytest.approx(min(thrust, 1.0 - RESERVED_SPREAD / 2.0))
    assert produced(TELLO, u)[1] > 0.0


def test_thrust_shifts_only_as_far_as_roll_needs():
    u = ControlAllocator(TELLO).allocate(0.95, (0.1, 0.0, 0.0))
    assert produced(TELLO, u)[:2] == pytest.approx((0.9, 0.1))
