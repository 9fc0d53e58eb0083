"""The cascade's stages alone, in the style of PX4's PositionControlTest and AttitudeControlTest."""

import math

import pytest

from autopilot.control.attitude import AttitudeControl
from autopilot.control.position import PositionControl
from autopilot.control.rate import RateControl
from autopilot.control.thrust_attitude import ThrustAttitude
from autopilot.control.velocity import VelocityControl
from sim.frames import quat_from_euler, quat_multiply, quat_rotate, quat_to_euler
from sim.quadrotor import load_vehicle

pytestmark = pytest.mark.unit

G = 9.81
TELLO = load_vehicle("tello")
FULL_THRUST_N = 4.0 * TELLO.rotor_thrust_max_n
ZERO = (0.0, 0.0, 0.0)
NAN3 = (math.nan, math.nan, math.nan)


def position_control() -> PositionControl:
    control = PositionControl()
    control.set_gains(1.0, 1.5, 0.1, 0.2)
    control.set_velocity_limits(5.0, 3.0, 1.5)
    return control


def velocity_control(tilt_deg: float = 45.0) -> VelocityControl:
    control = VelocityControl(G)
    control.set_gains(3.0, 0.5, 0.2, 4.0, 1.0, 0.3)
    force_per_thrust = FULL_THRUST_N / TELLO.mass_kg
    control.set_limits(10.0, math.radians(tilt_deg), 0.12 * force_per_thrust, 1.0 * force_per_thrust)
    return control


def thrust_attitude() -> ThrustAttitude:
    stage = ThrustAttitude(TELLO.mass_kg, FULL_THRUST_N, G)
    stage.set_thrust_limits(0.12, 1.0)
    return stage


def thrust_direction_ned(pos_sp_ned_m, tilt_deg: float = 45.0):
    """Given hover at the origin, when the setpoint is pos_sp: the thrust direction (body -z in NED)."""
    vel_sp = position_control().update(ZERO, ZERO, pos_sp_ned_m, NAN3)
    acc_sp = velocity_control(tilt_deg).update(ZERO, ZERO, vel_sp, NAN3, 0.01)
    thrust, q_sp = thrust_attitude().update(acc_sp, 0.0)
    return thrust, quat_rotate(q_sp, (0.0, 0.0, -1.0))


def tilt_deg_of(direction) -> float:
    return math.degrees(math.acos(-direction[2] / math.sqrt(sum(c * c for c in direction))))


def test_thrust_tilts_toward_a_horizontal_position_error():
    _, direction = thrust_direction_ned((1.0, 1.0, 0.0))
    assert direction[0] > 0.05 and direction[1] > 0.05
    assert direction[0] == pytest.approx(direction[1])
    assert direction[2] < 0.0  # still pushing up


def test_thrust_points_up_with_hover_thrust_when_there_is_no_error():
    thrust, direction = thrust_direction_ned(ZERO)
    assert thrust == pytest.approx(TELLO.hover_cmd)
    assert direction == pytest.approx((0.0, 0.0, -1.0))


@pytest.mark.parametrize("tilt_deg", [10.0, 30.0, 45.0])
def test_the_tilt_limit_holds_for_a_large_error(tilt_deg):
    _, direction = thrust_direction_ned((100.0, -40.0, 0.0), tilt_deg)
    assert tilt_deg_of(direction) == pytest.approx(tilt_deg, abs=1e-6)


def test_the_velocity_limits_hold():
    control = position_control()
    vn, ve, _ = control.update(ZERO, ZERO, (300.0, 400.0, 0.0), (2.0, 0.0, 0.0))
    assert math.hypot(vn, ve) == pytest.approx(5.0)
    assert vn / ve == pytest.approx(302.0 / 400.0, rel=0.01)  # direction kept
    assert control.update(ZERO, ZERO, (0.0, 0.0, -100.0), NAN3)[2] == pytest.approx(-3.0)  # climb
    assert control.update(ZERO, ZERO, (0.0, 0.0, 100.0), NAN3)[2] == pytest.approx(1.5)  # descent


def test_a_nan_position_axis_is_velocity_controlled():
    control = position_control()
    vel_sp = control.update((5.0, 5.0, -2.0), (0.0, 0.0, 0.0), (math.nan, math.nan, -2.0), (0.5, -0.5, math.nan))
    assert vel_sp == pytest.approx((0.5, -0.5, 0.0))
    assert control.update(ZERO, ZERO, NAN3, NAN3) == (0.0, 0.0, 0.0)


def test_velocity_integrators_do_not_wind_up_under_saturation():
    control = velocity_control()
    for _ in range(1000):  # 10 s asking for 50 m/s: the output sits at the tilt limit the whole time
        acc = control.update(ZERO, ZERO, (50.0, 0.0, 0.0), NAN3, 0.01)
    assert control.integral[0] == 0.0
    assert math.degrees(math.atan2(acc[0], G - acc[2])) == pytest.approx(45.0)
    # Once the demand is met, no stored integral keeps pushing.
    assert control.update(ZERO, ZERO, ZERO, NAN3, 0.01)[0] == pytest.approx(0.0, abs=0.02)


def test_velocity_integrator_does_integrate_when_not_saturated():
    control = velocity_control()
    for _ in range(100):
        control.update(ZERO, ZERO, (0.1, 0.0, 0.0), NAN3, 0.01)
    assert control.integral[0] == pytest.approx(0.1, rel=1e-6)


def test_the_thrust_limit_bounds_the_climb_acceleration():
    acc = velocity_control().update(ZERO, ZERO, (0.0, 0.0, -100.0), NAN3, 0.01)
    thrust, _ = thrust_attitude().update(acc, 0.0)
    assert thrust == pytest.approx(1.0)
    assert acc[2] == pytest.approx(G - FULL_THRUST_N / TELLO.mass_kg)


def test_the_attitude_setpoint_carries_the_yaw_setpoint():
    _, q_sp = thrust_attitude().update((1.0, -0.5, 0.0), 1.2)
    assert quat_to_euler(q_sp)[2] == pytest.approx(1.2)


def attitude_control() -> AttitudeControl:
    control = AttitudeControl()
    control.set_gains(1.25, 1.25, 0.5)
    control.set_rate_limits(10.0, 10.0, 10.0)
    return control


def test_attitude_error_gives_a_rate_toward_the_setpoint():
    rates = attitude_control().update(quat_from_euler(0.0, 0.0, 0.0), quat_from_euler(0.1, -0.05, 0.0))
    assert rates[0] == pytest.approx(1.25 * 0.1, rel=0.01)  # P times the angle for small errors
    assert rates[1] == pytest.approx(-1.25 * 0.05, rel=0.01)


def test_quaternion_error_takes_the_short_way_round():
    control = attitude_control()
    q = quat_from_euler(0.0, 0.0, math.radians(170.0))
    q_sp = quat_from_euler(0.0, 0.0, math.radians(-170.0))
    yaw_rate = control.update(q, q_sp)[2]
    assert yaw_rate > 0.0  # +20 degrees through 180, not -340
    # PX4: the roll/pitch gain on yaw_w (0.5 / 1.25) of the half angle; about MC_YAW_P times the angle
    assert yaw_rate == pytest.approx(2.0 * 1.25 * math.sin(0.4 * math.radians(10.0)))
    assert control.update(q, tuple(-c for c in q_sp))[2] == pytest.approx(yaw_rate)  # -q is the same attitude


@pytest.mark.parametrize("heading_error_deg", [30.0, 90.0, 179.0])
def test_a_heading_change_leaves_the_tilt_correction_as_it_is(heading_error_deg):
    """The thrust axis first: the roll and pitch rates that correct a tilt error do not turn with the heading error."""
    control = attitude_control()
    q = quat_from_euler(math.radians(20.0), math.radians(-10.0), math.radians(90.0))
    q_sp = quat_from_euler(math.radians(-15.0), math.radians(5.0), math.radians(90.0))
    tilt_only = control.update(q, q_sp)
    # the same thrust axis, the heading turned about it
    turned = control.update(q, quat_multiply(q_sp, quat_from_euler(0.0, 0.0, math.radians(heading_error_deg))))
    assert turned[:2] == pytest.approx(tilt_only[:2], abs=0.02 * math.hypot(*tilt_only[:2]))
    assert turned[2] > tilt_only[2]  # and it turns towards the new heading


def test_attitude_rates_are_limited():
    control = attitude_control()
    control.set_rate_limits(0.2, 0.2, 0.1)
    level = quat_from_euler(0.0, 0.0, 0.0)
    assert control.update(level, quat_from_euler(1.0, 0.0, 0.0))[0] == pytest.approx(0.2)
    assert control.update(level, quat_from_euler(0.0, -1.0, 0.0))[1] == pytest.approx(-0.2)
    assert control.update(level, quat_from_euler(0.0, 0.0, 2.0))[2] == pytest.approx(0.1)


def rate_control() -> RateControl:
    control = RateControl()
    control.set_gains((6.0, 6.0, 6.0), (1.0, 1.0, 1.0), (0.4, 0.4, 0.4))
    control.set_integrator_limits((0.3, 0.3, 0.3))
    control.set_derivative_cutoff(30.0)
    return control


def test_rate_control_p_term_and_no_derivative_kick_on_a_setpoint_step():
    control = rate_control()
    torque = control.update(ZERO, (0.1, -0.2, 0.05), 0.002)
    assert torque == pytest.approx((0.6, -1.2, 0.3), rel=0.01)


def test_rate_integrator_freezes_on_a_saturated_axis_and_is_bounded():
    control = rate_control()
    for _ in range(500):
        frozen = control.update(ZERO, (1.0, 1.0, 0.0), 0.002, saturation=(1.0, 0.0, 0.0))
    assert frozen[0] == pytest.approx(6.0)  # no I contribution on the saturated roll axis
    assert frozen[1] == pytest.approx(6.0 + 0.3)  # pitch integrated up to its limit, 0.3
    control.reset()
    assert control.update(ZERO, ZERO, 0.002) == (0.0, 0.0, 0.0)


def test_rate_derivative_opposes_angular_acceleration():
    control = rate_control()
    control.update(ZERO, ZERO, 0.002)
    for _ in range(50):
        torque = control.update((1.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.002)
    assert torque[0] == pytest.approx(0.0, abs=1e-6)  # the kick decays once the rate is steady
    control.reset()
    control.update(ZERO, ZERO, 0.002)
    torque = control.update((0.01, 0.0, 0.0), (0.01, 0.0, 0.0), 0.002)
    assert torque[0] < 0.0
