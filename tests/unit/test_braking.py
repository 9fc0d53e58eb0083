"""Braking at speed: the jerk-limited stopping reference, and the cascade flying it (and raw steps) on the tello.

A hold, land or reversal entered at 2-3 m/s must not cost height (the vertical axis keeps
priority), must not swing past the stopping point, and a landing after it must touch down gently.
"""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from autopilot.control.braking import Braking
from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.flight_control import FlightControl
from autopilot.params import ParamStore
from sim.quadrotor import PHYSICS_DT_US, QuadrotorSim, load_vehicle

pytestmark = pytest.mark.unit

DT_S = PHYSICS_DT_US * 1e-6
CRUISE_DOWN_M = -3.0
LAND_SPEED_MPS = 0.7


@given(vn=st.floats(0.05, 4.0), ve=st.floats(-4.0, 4.0), vd=st.floats(-2.0, 2.0), along=st.floats(-3.0, 3.0),
       acc=st.floats(1.0, 6.0), jerk=st.floats(2.0, 30.0))
def test_the_stop_is_continuous_and_within_its_acceleration_and_jerk(vn, ve, vd, along, acc, jerk):
    speed = math.hypot(vn, ve, vd)
    accelerating = tuple(along * v / speed for v in (vn, ve, vd))  # speeding up (along > 0) or braking already
    braking = Braking((1.0, 2.0, -3.0), (vn, ve, vd), accelerating, acc, jerk, start_us=1_000_000)
    start = braking.at(1_000_000)
    assert start.pos_ned_m == pytest.approx((1.0, 2.0, -3.0))
    assert start.vel_ned_mps == pytest.approx((vn, ve, vd))
    # ... and the present acceleration, unless that is a harder braking than acc allows.
    assert start.acc_ned_mps2 == pytest.approx(tuple(max(along, -acc) * v / speed for v in (vn, ve, vd)), abs=1e-9)
    # Easing off a deceleration too hard for the speed left may need a steeper ramp than the jerk limit.
    jerk_used = max(jerk, min(-along, acc) ** 2 / (2.0 * speed))
    top_speed = speed + max(along, 0.0) ** 2 / (2.0 * jerk)  # speeding up until the acceleration is gone
    step_us = 1000
    steps = int(braking.duration_s * 1e6 / step_us) + 2
    previous = start
    for k in range(1, steps + 1):
        now = braking.at(1_000_000 + k * step_us)
        # Position, velocity and acceleration all change by at most what the limits allow in a step.
        assert math.dist(now.pos_ned_m, previous.pos_ned_m) <= top_speed * step_us * 1e-6 + 1e-9
        assert math.dist(now.vel_ned_mps, previous.vel_ned_mps) <= max(acc, along) * step_us * 1e-6 + 1e-9
        assert math.dist(now.acc_ned_mps2, previous.acc_ned_mps2) <= jerk_used * step_us * 1e-6 * (1 + 1e-6) + 1e-9
        assert math.hypot(*now.acc_ned_mps2) <= max(acc, along) + 1e-9
        previous = now
    assert braking.done(1_000_000 + steps * step_us)
    assert previous.pos_ned_m == pytest.approx(braking.stop_ned_m, abs=1e-9)
    assert previous.vel_ned_mps == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)


def test_the_stopping_distance_is_the_s_curve_s():
    # From 3 m/s at 3 m/s^2 and 8 m/s^3: v^2 / 2a plus v a / 2j of jerk ramps.
    level = (0.0, 0.0, 0.0)
    braking = Braking((0.0, 0.0, -3.0), (3.0, 0.0, 0.0), level, 3.0, 8.0, 0)
    assert braking.stop_ned_m == pytest.approx((1.5 + 3.0 * 3.0 / 16.0, 0.0, -3.0))
    assert braking.duration_s == pytest.approx(3.0 / 3.0 + 3.0 / 8.0)
    # A slow start never reaches the full deceleration: it peaks at sqrt(v j).
    short = Braking((0.0, 0.0, 0.0), (0.0, 0.5, 0.0), level, 3.0, 8.0, 0)
    assert short.duration_s == pytest.approx(2.0 * math.sqrt(0.5 / 8.0))
    assert max(math.hypot(*short.at(t).acc_ned_mps2) for t in range(0, 600_000, 1000)) == pytest.approx(2.0, abs=1e-2)
    # Still speeding up at 2 m/s^2: a quarter second of easing off first, so the stop is longer.
    speeding_up = Braking((0.0, 0.0, -3.0), (3.0, 0.0, 0.0), (2.0, 0.0, 0.0), 3.0, 8.0, 0)
    assert speeding_up.at(0).acc_ned_mps2 == pytest.approx((2.0, 0.0, 0.0))
    # Ramp from -2 to 3 m/s^2 (losing 5/16 m/s), hold 3 m/s^2, ramp back to 0 (losing 9/16 m/s).
    assert speeding_up.duration_s == pytest.approx(5.0 / 8.0 + (3.0 - 5.0 / 16.0 - 9.0 / 16.0) / 3.0 + 3.0 / 8.0)
    assert speeding_up.stop_ned_m[0] > braking.stop_ned_m[0] + 0.5


def test_a_vehicle_at_rest_has_nothing_to_brake():
    braking = Braking((4.0, 5.0, -6.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 3.0, 8.0, 500)
    assert braking.done(500) and braking.stop_ned_m == (4.0, 5.0, -6.0)
    with pytest.raises(ValueError, match="positive"):
        Braking((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 8.0, 0)


class Flight:
    """The tello cruising north at `speed_mps` at 3 m height under the full cascade, over an open floor."""

    def __init__(self, speed_mps: float) -> None:
        vehicle = load_vehicle()
        self.store = ParamStore.default(vehicle)
        self.sim = QuadrotorSim(vehicle, None, (0.0, 0.0, CRUISE_DOWN_M))
        self.control = FlightControl(self.store, vehicle)
        self.touchdown_mps: float | None = None
        self.fly(6.0, lambda t_s: TrajectorySetpoint((speed_mps * t_s, 0.0, CRUISE_DOWN_M), (speed_mps, 0.0, 0.0),
                                                     (0.0, 0.0, 0.0), yaw_rad=0.0))
        assert self.sim.state.vel_ned_mps[0] == pytest.approx(speed_mps, abs=0.05)

    def fly(self, seconds: float, setpoint) -> list[tuple[float, float, float]]:
        """Fly setpoint(seconds since this call) for `seconds`; the positions flown (NED m)."""
        start_us = self.sim.time_us
        flown = []
        for _ in range(round(seconds / DT_S)):
            now_us = self.sim.time_us
            descent_mps = self.sim.state.vel_ned_mps[2]
            self.sim.step(self.control.update(self.sim.state, setpoint((now_us - start_us) * 1e-6), now_us), DT_S)
            if self.sim.landed and self.touchdown_mps is None:
                self.touchdown_mps = descent_mps
            flown.append(self.sim.state.pos_ned_m)
        assert self.sim.crash is None
        return flown

    def braking(self) -> Braking:
        """The stop the commander starts on entering a hold or land here (its default limits)."""
        state = self.sim.state
        return Braking(state.pos_ned_m, state.vel_ned_mps, state.acc_ned_mps2, self.store.get("TH_BRAKE_ACC"),
                       self.store.get("MPC_JERK_AUTO"), 0)


def braking_then(braking: Braking, after):
    """Follow the stop, then after(stop point) once it has come to rest."""
    def setpoint(t_s: float) -> TrajectorySetpoint:
        t_us = round(t_s * 1e6)
        if braking.done(t_us):
            return after(braking.stop_ned_m)
        ref = braking.at(t_us)
        return TrajectorySetpoint(ref.pos_ned_m, ref.vel_ned_mps, ref.acc_ned_mps2, yaw_rad=0.0)
    return setpoint


def hold(stop):
    return TrajectorySetpoint.hold(stop, 0.0)


def land(stop):
    return TrajectorySetpoint((stop[0], stop[1], math.nan), (math.nan, math.nan, LAND_SPEED_MPS), yaw_rad=0.0)


@pytest.mark.parametrize("speed_mps", [2.0, 3.0])
def test_braking_into_a_hold_keeps_height_and_stops_at_the_stopping_point(speed_mps):
    flight = Flight(speed_mps)
    braking = flight.braking()
    flown = flight.fly(braking.duration_s + 5.0, braking_then(braking, hold))
    stop_n, _, stop_d = braking.stop_ned_m
    assert max(d for _, _, d in flown) - stop_d <= 0.2      # height lost (down is positive)
    assert max(n for n, _, _ in flown) - stop_n <= 0.3      # past the stopping point
    assert math.dist(flown[-1], braking.stop_ned_m) < 0.1   # and settled there


@pytest.mark.parametrize("speed_mps", [2.0, 3.0])
def test_braking_into_land_keeps_height_until_stopped_and_touches_down_gently(speed_mps):
    flight = Flight(speed_mps)
    braking = flight.braking()
    flown = flight.fly(braking.duration_s + 6.0, braking_then(braking, land))
    braking_steps = round(braking.duration_s / DT_S)
    stop_n, _, stop_d = braking.stop_ned_m
    assert max(d for _, _, d in flown[:braking_steps]) - stop_d <= 0.2
    assert max(n for n, _, _ in flown) - stop_n <= 0.3
    assert flight.sim.landed and flight.touchdown_mps is not None
    assert flight.touchdown_mps < 1.0


@pytest.mark.parametrize("speed_mps", [2.0, 3.0])
def test_a_raw_step_to_a_hold_at_speed_costs_no_height_and_does_not_swing_back_past_it(speed_mps):
    # No braking reference: the hold point is where the step came (offboard users can do this).
    flight = Flight(speed_mps)
    entry = flight.sim.state.pos_ned_m
    flown = flight.fly(8.0, lambda t_s: hold(entry))
    assert max(d for _, _, d in flown) - entry[2] <= 0.2
    assert min(n for n, _, _ in flown) - entry[0] >= -0.3
    assert math.dist(flown[-1], entry) < 0.15


@pytest.mark.parametrize("speed_mps", [2.0, 3.0])
def test_a_reversal_step_does_not_dip(speed_mps):
    # The reference turns round on the spot: from north at speed_mps to south at speed_mps.
    flight = Flight(speed_mps)
    n0, e0, _ = flight.sim.state.pos_ned_m
    seconds = 8.0
    flown = flight.fly(seconds, lambda t_s: TrajectorySetpoint((n0 - speed_mps * t_s, e0, CRUISE_DOWN_M),
                                                               (-speed_mps, 0.0, 0.0), (0.0, 0.0, 0.0), yaw_rad=0.0))
    assert max(d for _, _, d in flown) - CRUISE_DOWN_M <= 0.2
    # It has caught the reference up again (the velocity integrator is still turning round against drag).
    assert math.dist(flown[-1], (n0 - speed_mps * seconds, e0, CRUISE_DOWN_M)) < 0.25


def test_a_climbing_diagonal_step_from_the_ground_settles_without_falling_back():
    # MAVSDK's offboard set_position_ned to 3.6 m away and 2 m up, straight from the ground: the climb
    # and the tilt saturate the mixer together, which must not take the thrust the vertical axis needs.
    vehicle = load_vehicle()
    sim = QuadrotorSim(vehicle, None, (0.0, 0.0, -vehicle.box_half_extents_m[2]))
    control = FlightControl(ParamStore.default(vehicle), vehicle)
    target = (3.0, 2.0, sim.state.pos_ned_m[2] - 2.0)
    lowest_once_up = None   # the largest down position after first reaching the target height
    for _ in range(round(5.0 / DT_S)):
        sim.step(control.update(sim.state, TrajectorySetpoint.hold(target, 0.0), sim.time_us), DT_S)
        down = sim.state.pos_ned_m[2]
        if lowest_once_up is not None or down <= target[2] + 0.2:
            lowest_once_up = down if lowest_once_up is None else max(lowest_once_up, down)
    assert sim.crash is None and not sim.landed
    assert lowest_once_up is not None and lowest_once_up - target[2] <= 0.5   # never sank back towards the floor
    assert math.dist(sim.state.pos_ned_m, target) < 0.3 and math.hypot(*sim.state.vel_ned_mps) < 0.2
