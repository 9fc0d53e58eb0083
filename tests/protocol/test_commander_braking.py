"""Mode entry at speed, flown in process on a fake clock: HOLD, LAND, RTL and a reversing DO_REPOSITION
entered at 2-3 m/s brake smoothly to the stopping point instead of jumping the setpoint."""

import math

import pytest

from autopilot.control.braking import Braking
from autopilot.control.setpoint import TrajectorySetpoint
from sim.mavlink import FlightMode
from tests.autopilot_process import in_process_vehicle
from tests.protocol.test_commander import Clock, fly, settled

pytestmark = pytest.mark.protocol

CRUISE_HEIGHT_M = 3.0


class Cruise:
    """An offboard stream flying north at `speed_mps` from `start_ned_m`, started at `start_us`."""

    def __init__(self, start_ned_m, speed_mps, start_us):
        self.start_ned_m, self.speed_mps, self.start_us = start_ned_m, speed_mps, start_us
        self.lost = False

    def engage_refusal(self, now_us):
        return None

    def setpoint(self, state, now_us):
        if self.lost:
            return None
        n, e, d = self.start_ned_m
        t_s = (now_us - self.start_us) * 1e-6
        return TrajectorySetpoint((n + self.speed_mps * t_s, e, d), (self.speed_mps, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0)


def cruising_north(speed_mps):
    """A vehicle in OFFBOARD flying north at `speed_mps`, 3 m up, settled on that motion."""
    vehicle, clock = in_process_vehicle(), Clock()
    vehicle.store.set("MIS_TAKEOFF_ALT", CRUISE_HEIGHT_M)
    commander = vehicle.commander
    assert commander.arm(vehicle.landed, clock.now_us).accepted
    assert commander.takeoff(None, vehicle.state, vehicle.landed, clock.now_us).accepted
    assert fly(vehicle, clock, 15.0, until=lambda v: v.commander.mode is FlightMode.LOITER and settled(v))
    vehicle.cruise = Cruise(vehicle.state.pos_ned_m, speed_mps, clock.now_us)
    vehicle.attach_offboard(vehicle.cruise)
    assert commander.set_mode(FlightMode.OFFBOARD, vehicle.state, vehicle.landed, clock.now_us).accepted
    fly(vehicle, clock, 6.0)
    assert vehicle.state.vel_ned_mps[0] == pytest.approx(speed_mps, abs=0.05)
    return vehicle, clock


def stopping_point(vehicle):
    """Where a stop from the vehicle's present motion at the default braking limits comes to rest."""
    state, get = vehicle.state, vehicle.store.get
    return Braking(state.pos_ned_m, state.vel_ned_mps, state.acc_ned_mps2, get("TH_BRAKE_ACC"),
                   get("MPC_JERK_AUTO"), 0).stop_ned_m


class Trace:
    """Records the flight after a mode change: positions (NED m) and the descent rate at touchdown."""

    def __init__(self):
        self.flown = []
        self.touchdown_mps = None
        self._descent_mps = 0.0

    def __call__(self, vehicle):
        if vehicle.sim.landed and self.touchdown_mps is None:   # ground contact, not the land detector's verdict
            self.touchdown_mps = self._descent_mps
        self._descent_mps = vehicle.state.vel_ned_mps[2]
        self.flown.append(vehicle.state.pos_ned_m)
        return False

    def height_lost_m(self, from_down_m):
        return max(d for _, _, d in self.flown) - from_down_m


@pytest.mark.parametrize(("speed_mps", "how"), [(2.0, "mode"), (3.0, "mode"), (3.0, "stream loss")])
def test_hold_at_speed_brakes_to_the_stopping_point_without_losing_height(speed_mps, how):
    vehicle, clock = cruising_north(speed_mps)
    entry, stop = vehicle.state.pos_ned_m, stopping_point(vehicle)
    if how == "mode":
        assert vehicle.commander.set_mode(FlightMode.LOITER, vehicle.state, vehicle.landed, clock.now_us).accepted
    else:
        vehicle.cruise.lost = True
    trace = Trace()
    fly(vehicle, clock, 6.0, until=trace)
    assert vehicle.commander.mode is FlightMode.LOITER
    # The stop is short (about 1 m from 2 m/s, 2 m from 3 m/s), straight ahead, at the same height.
    assert 0.5 < stop[0] - entry[0] < 2.5 and stop[1:] == pytest.approx(entry[1:], abs=0.05)
    assert trace.height_lost_m(entry[2]) <= 0.2
    assert max(n for n, _, _ in trace.flown) - stop[0] <= 0.3
    assert math.dist(vehicle.state.pos_ned_m, stop) < 0.1


@pytest.mark.parametrize("speed_mps", [2.0, 3.0])
def test_land_at_speed_brakes_first_and_touches_down_gently_below_the_stop(speed_mps):
    vehicle, clock = cruising_north(speed_mps)
    entry, stop = vehicle.state.pos_ned_m, stopping_point(vehicle)
    assert vehicle.commander.land(vehicle.state, clock.now_us).accepted
    trace = Trace()
    fly(vehicle, clock, 1.0, until=trace)   # the braking (it lasts about a second)
    assert trace.height_lost_m(entry[2]) <= 0.2
    fly(vehicle, clock, 10.0, until=trace)
    assert vehicle.landed and trace.touchdown_mps is not None and trace.touchdown_mps < 1.0
    assert max(n for n, _, _ in trace.flown) - stop[0] <= 0.3
    assert math.hypot(vehicle.state.pos_ned_m[0] - stop[0], vehicle.state.pos_ned_m[1] - stop[1]) < 0.2
    assert vehicle.sim.crash is None


@pytest.mark.parametrize("speed_mps", [2.0, 3.0])
def test_a_reposition_behind_the_vehicle_turns_round_without_dipping(speed_mps):
    vehicle, clock = cruising_north(speed_mps)
    n, e, d = vehicle.state.pos_ned_m
    target = (n - 6.0, e, d)
    assert vehicle.commander.reposition(target, 0.0, vehicle.state, vehicle.landed, clock.now_us).accepted
    trace = Trace()
    fly(vehicle, clock, 12.0, until=trace)
    assert trace.height_lost_m(d) <= 0.2
    assert math.dist(vehicle.state.pos_ned_m, target) < 0.3


def test_rtl_at_speed_brakes_then_flies_home_without_dipping():
    vehicle, clock = cruising_north(3.0)
    d = vehicle.state.pos_ned_m[2]
    assert vehicle.commander.return_home(vehicle.state, vehicle.landed, clock.now_us).accepted
    trace = Trace()
    fly(vehicle, clock, 4.0, until=trace)
    assert trace.height_lost_m(d) <= 0.2
    assert vehicle.commander.mode is FlightMode.RTL
