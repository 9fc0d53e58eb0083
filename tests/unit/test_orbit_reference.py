"""PX4's Orbit mode reference (autopilot/orbit_reference.py): parameters as FlightTaskOrbit sanitises them,
the approach onto the circle, the circle itself and the yaw behaviours."""

import math

import pytest

from autopilot.orbit_reference import OrbitLimits, OrbitReference, OrbitYaw

pytestmark = pytest.mark.unit

DT_US = 10_000
LIMITS = OrbitLimits()


def on_circle_at(orbit: OrbitReference, bearing_rad: float, offset_m: float = 0.0) -> tuple[float, float, float]:
    n0, e0, d0 = orbit.centre_ned_m
    r = orbit.radius_m + offset_m
    return (n0 + r * math.cos(bearing_rad), e0 + r * math.sin(bearing_rad), d0)


def test_activation_orbits_the_vehicle_position_at_px4_defaults():
    orbit = OrbitReference(LIMITS, (3.0, 4.0, -5.0), yaw_rad=0.5)
    assert orbit.centre_ned_m == (3.0, 4.0, -5.0)
    assert (orbit.radius_m, orbit.velocity_mps, orbit.yaw_behaviour) == (1.0, 1.0, OrbitYaw.FRONT_TO_CENTER)


@pytest.mark.parametrize("radius, velocity, expected_radius, expected_velocity", [
    (10.0, 2.0, 10.0, 2.0),              # MAVSDK's do_orbit example: feasible as given
    (-10.0, 2.0, 10.0, -2.0),            # a negative radius is counter-clockwise
    (10.0, 20.0, 10.0, math.sqrt(20.0)),  # 10 m/s cap, then v^2 < 2 m/s^2 * r lowers the speed
    (0.2, 1.0, 1.0, 1.0),                # radius clipped up to 1 m
    (5000.0, 3.0, 1000.0, 3.0),          # and down to MC_ORBIT_RAD_MAX
    (math.nan, math.nan, 1.0, 1.0),      # NaN keeps the activation values
])
def test_command_parameters_are_sanitised_as_px4(radius, velocity, expected_radius, expected_velocity):
    orbit = OrbitReference(LIMITS, (0.0, 0.0, -5.0), 0.0)
    orbit.command(radius_m=radius, velocity_mps=velocity)
    assert orbit.radius_m == pytest.approx(expected_radius)
    assert orbit.velocity_mps == pytest.approx(expected_velocity)
    assert orbit.signed_radius_m == pytest.approx(math.copysign(expected_radius, expected_velocity))


def test_a_nan_velocity_keeps_the_speed_and_a_new_radius_sets_the_direction():
    orbit = OrbitReference(LIMITS, (0.0, 0.0, -5.0), 0.0)
    orbit.command(radius_m=10.0, velocity_mps=3.0)
    orbit.command(radius_m=-12.0)
    assert (orbit.radius_m, orbit.velocity_mps) == (12.0, -3.0)
    orbit.command(centre_ne_m=(7.0, 8.0))
    assert orbit.centre_ned_m == (7.0, 8.0, -5.0)
    orbit.command(centre_down_m=-10.0, yaw_behaviour=9.0)   # an unknown behaviour is ignored
    assert orbit.centre_ned_m == (7.0, 8.0, -10.0) and orbit.yaw_behaviour == OrbitYaw.FRONT_TO_CENTER


@pytest.mark.parametrize("velocity", [2.0, -2.0])
def test_on_the_circle_the_setpoint_is_tangential_with_centripetal_feed_forward(velocity):
    orbit = OrbitReference(LIMITS, (0.0, 0.0, -10.0), 0.0)
    orbit.command(radius_m=math.copysign(10.0, velocity), velocity_mps=abs(velocity))
    sp = orbit.setpoint(on_circle_at(orbit, 0.0), (0.0, 0.0, 0.0), 0)   # due north of the centre
    assert math.isnan(sp.pos_ned_m[0]) and math.isnan(sp.pos_ned_m[1]) and sp.pos_ned_m[2] == -10.0
    # clockwise seen from above: north of the centre, the vehicle moves east
    assert sp.vel_ned_mps == pytest.approx((0.0, velocity, 0.0))
    assert sp.acc_ned_mps2[:2] == pytest.approx((-velocity ** 2 / 10.0, 0.0))
    assert not orbit.in_approach


def test_off_the_radius_the_circle_setpoint_pulls_back():
    orbit = OrbitReference(LIMITS, (0.0, 0.0, -10.0), 0.0)
    orbit.command(radius_m=10.0, velocity_mps=2.0)
    sp = orbit.setpoint(on_circle_at(orbit, math.pi / 2, offset_m=0.5), (0.0, 0.0, 0.0), 0)   # east, 0.5 m out
    assert sp.vel_ned_mps[:2] == pytest.approx((-2.0, -0.5))


@pytest.mark.parametrize("behaviour, bearing_deg, expected_yaw_deg, feed_forward", [
    (OrbitYaw.FRONT_TO_CENTER, 0.0, 180.0, True),     # north of the centre, facing south at it
    (OrbitYaw.FRONT_TO_CENTER, 90.0, -90.0, True),
    (OrbitYaw.FRONT_TANGENT, 0.0, 90.0, True),        # clockwise: facing east, the way it flies
    (OrbitYaw.HOLD_INITIAL_HEADING, 90.0, 30.0, False),
])
def test_yaw_behaviours(behaviour, bearing_deg, expected_yaw_deg, feed_forward):
    fast = OrbitLimits(yawrate_max_radps=1e9)   # no slew, to see the target heading
    orbit = OrbitReference(fast, (0.0, 0.0, -10.0), math.radians(30.0))
    orbit.command(radius_m=10.0, velocity_mps=2.0, yaw_behaviour=float(behaviour))
    orbit.setpoint(on_circle_at(orbit, 0.0), (0.0, 0.0, 0.0), 0)
    sp = orbit.setpoint(on_circle_at(orbit, math.radians(bearing_deg)), (0.0, 0.0, 0.0), DT_US)
    assert (math.degrees(sp.yaw_rad) - expected_yaw_deg + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-9)
    assert (sp.yawspeed_radps == pytest.approx(0.2)) if feed_forward else math.isnan(sp.yawspeed_radps)


def test_uncontrolled_yaw_sets_no_heading():
    orbit = OrbitReference(LIMITS, (0.0, 0.0, -10.0), 0.0)
    orbit.command(radius_m=10.0, velocity_mps=2.0, yaw_behaviour=float(OrbitYaw.UNCONTROLLED))
    sp = orbit.setpoint(on_circle_at(orbit, 1.0), (0.0, 0.0, 0.0), 0)
    assert math.isnan(sp.yaw_rad) and math.isnan(sp.yawspeed_radps)


def test_the_heading_turns_at_most_at_mpc_yawrauto_max():
    orbit = OrbitReference(LIMITS, (0.0, 0.0, -10.0), 0.0)
    orbit.command(radius_m=10.0, velocity_mps=2.0)
    yaws = [orbit.setpoint(on_circle_at(orbit, 0.0), (0.0, 0.0, 0.0), i * DT_US).yaw_rad for i in range(200)]
    steps = [abs(b - a) for a, b in zip(yaws, yaws[1:], strict=False)]
    assert max(steps) <= LIMITS.yawrate_max_radps * DT_US * 1e-6 + 1e-12
    assert abs(yaws[-1]) > abs(yaws[0])   # on its way round to face the centre (south)


def fly(orbit: OrbitReference, pos, seconds: float, start_us: int = 0):
    """A vehicle that follows the reference exactly: the position setpoint when there is one, else the velocity."""
    trace = []
    vel = (0.0, 0.0, 0.0)
    for i in range(int(seconds * 1e6 / DT_US)):
        sp = orbit.setpoint(pos, vel, start_us + i * DT_US)
        vel = tuple(0.0 if math.isnan(v) else v for v in sp.vel_ned_mps)
        if not math.isnan(sp.pos_ned_m[0]):
            pos = sp.pos_ned_m
        else:
            pos = (pos[0] + vel[0] * DT_US * 1e-6, pos[1] + vel[1] * DT_US * 1e-6, sp.pos_ned_m[2])
        trace.append((pos, vel, orbit.in_approach))
    return trace


def test_the_approach_is_acceleration_limited_and_ends_on_the_circle():
    # MAVSDK's do_orbit example: 10 m around a point about 40 m away, 10 m higher than the vehicle.
    orbit = OrbitReference(LIMITS, (0.0, 0.0, -2.5), 0.0)
    orbit.command(radius_m=10.0, velocity_mps=2.0, centre_ne_m=(32.7, -43.6), centre_down_m=-12.5)
    trace = fly(orbit, (0.0, 0.0, -2.5), 60.0)
    speeds = [math.sqrt(sum(v * v for v in vel)) for _, vel, approaching in trace if approaching]
    assert speeds and max(speeds) <= LIMITS.approach_speed_mps + 1e-9
    max_gain_mps = LIMITS.approach_acc_mps2 * DT_US * 1e-6
    assert max(b - a for a, b in zip(speeds, speeds[1:], strict=False)) <= max_gain_mps + 1e-9
    # braking to stop at the circle; the circle takes over within about 1 m of it (PX4's acceptance)
    assert max(speeds) == pytest.approx(LIMITS.approach_speed_mps) and speeds[-1] < 1.5
    pos, _, approaching = trace[-1]
    assert not approaching
    assert math.hypot(pos[0] - 32.7, pos[1] + 43.6) == pytest.approx(10.0, abs=0.2) and pos[2] == -12.5


def test_one_revolution_takes_the_circumference_over_the_speed_and_stays_on_the_radius():
    orbit = OrbitReference(LIMITS, (0.0, 0.0, -10.0), 0.0)
    orbit.command(radius_m=10.0, velocity_mps=2.0)
    period_s = 2.0 * math.pi * 10.0 / 2.0
    trace = fly(orbit, on_circle_at(orbit, 0.0), period_s)
    radii = [math.hypot(p[0], p[1]) for p, _, _ in trace]
    assert max(abs(r - 10.0) for r in radii) < 0.05
    end = trace[-1][0]
    assert math.hypot(end[0] - 10.0, end[1]) < 0.5   # back where it started


def test_a_vehicle_at_the_centre_leaves_northwards():
    orbit = OrbitReference(LIMITS, (0.0, 0.0, -5.0), 0.0)
    orbit.command(radius_m=5.0, velocity_mps=1.0)
    trace = fly(orbit, (0.0, 0.0, -5.0), 1.0)
    assert trace[-1][0][0] > 0.0 and trace[-1][0][1] == pytest.approx(0.0)
