"""MissionExecutive flying the real quadrotor model through FlightControl, free-running (no sockets).

The planner's style of mission: a takeoff, then a waypoint every 0.75 s of a timed trajectory,
each preceded by DO_CHANGE_SPEED carrying the leg's mean speed, then the end (hold or land).
"""

import itertools
import math

import pytest

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.flight_control import FlightControl
from autopilot.land_detector import LandDetector
from autopilot.mission.geometry import MissionFrames
from autopilot.mission.store import MissionStore
from autopilot.navigator.mission import MissionExecutive
from autopilot.params import ParamStore
from sim.geodesy import DEFAULT_HOME, LocalProjection
from sim.mavlink import MavFrame, MissionItem
from sim.quadrotor import PHYSICS_DT_US, QuadrotorSim, load_vehicle

pytestmark = pytest.mark.unit

NAN = math.nan
COMMANDER_PERIOD_US = 20_000
CRUISE_Z_M = -2.0
SPEED_MPS = 1.5
SPACING_S = 0.75


def local(seq, command, north_m=0.0, east_m=0.0, down_m=0.0, p1=0.0, p2=0.0, p4=NAN, current=0) -> MissionItem:
    return MissionItem(seq, MavFrame.LOCAL_NED, command, current, 1, p1, p2, 0.0, p4,
                      round(north_m * 1e4), round(east_m * 1e4), down_m)


def speed(seq, mps) -> MissionItem:
    return MissionItem(seq, MavFrame.MISSION, 178, 0, 1, 1.0, mps, -1.0, 0.0, 0, 0, NAN)


def planned(t_s: float) -> tuple[float, float, float]:
    """An S-curve: north at SPEED_MPS after a 0.8 m/s^2 ramp, east a sine, 2 m up; NED metres at time t_s."""
    ramp_s = SPEED_MPS / 0.8
    north = SPEED_MPS * (t_s * t_s / (2 * ramp_s) if t_s < ramp_s else t_s - ramp_s / 2)
    return (north, 1.5 * math.sin(2 * math.pi * north / 12.0), CRUISE_Z_M)


PLAN_S = 12.0


def dense_mission(end_command: int) -> list[MissionItem]:
    items = [local(0, 22, down_m=CRUISE_Z_M, current=1)]
    times = [SPACING_S * i for i in range(int(PLAN_S / SPACING_S) + 1)]
    for t0, t1 in itertools.pairwise(times):
        a, b = planned(t0), planned(t1)
        items.append(speed(len(items), math.dist(a, b) / (t1 - t0)))
        items.append(local(len(items), 16, *b, p2=0.3))
    if end_command == 21:
        items.append(local(len(items), 21, *planned(times[-1])[:2], 0.0))
    return items, times


class Flight:
    """The closed loop: executive at the commander's 50 Hz, flight control and physics at 500 Hz."""

    def __init__(self, items: list[MissionItem]) -> None:
        vehicle = load_vehicle("tello")
        self.params = ParamStore.default(vehicle)
        self.sim = QuadrotorSim(vehicle, None, (0.0, 0.0, -vehicle.box_half_extents_m[2]))
        self.fc = FlightControl(self.params, vehicle)
        self.land_detector = LandDetector(self.params, vehicle)
        self.store = MissionStore()
        self.store.replace(tuple(items))
        frames = MissionFrames(LocalProjection(*DEFAULT_HOME), DEFAULT_HOME[2])
        self.executive = MissionExecutive(self.store, frames, self.params)
        self.reached: list[int] = []
        self.track: list[tuple[int, tuple[float, float, float]]] = []
        self.setpoint: TrajectorySetpoint | None = None

    def fly(self, until_s: float, stop=lambda flight: False) -> None:
        now_us = self.sim.time_us
        end_us = now_us + int(until_s * 1e6)
        while now_us < end_us and not stop(self):
            state = self.sim.state
            if now_us % COMMANDER_PERIOD_US == 0:
                self.setpoint = self.executive.setpoint(state, now_us, self._landed(state, now_us))
                self.reached += self.executive.pop_reached()
                self.track.append((now_us, state.pos_ned_m))
            self.sim.step(self.fc.update(state, self.setpoint, now_us), PHYSICS_DT_US * 1e-6)
            now_us = self.sim.time_us
        assert self.sim.crash is None

    def _landed(self, state, now_us: int) -> bool:
        """The land detector's decision, fed as the vehicle feeds it."""
        flying = self.setpoint is not None
        thrust = self.fc.snapshot.thrust_norm if flying else 0.0
        return self.land_detector.update(state, thrust, self.setpoint.vel_ned_mps[2] if flying else 0.0, now_us).landed


def test_a_dense_waypoint_list_is_flown_as_timed_and_held_at_the_end():
    items, times = dense_mission(end_command=16)
    flight = Flight(items)
    flight.fly(6.0, stop=lambda f: 0 in f.reached)
    takeoff_done_us = flight.sim.time_us
    flight.fly(PLAN_S + 8.0)
    errors = []
    for t_us, pos in flight.track:
        t_s = (t_us - takeoff_done_us) * 1e-6
        if 0.0 <= t_s <= PLAN_S:
            errors.append(math.dist(pos, planned(t_s)))
    rms = math.sqrt(sum(e * e for e in errors) / len(errors))
    assert rms < 0.35 and max(errors) < 0.7, (rms, max(errors))
    assert flight.reached == list(range(len(items)))
    assert flight.executive.complete and flight.executive.mission_state(True) == 5
    final = flight.sim.state
    assert math.dist(final.pos_ned_m, planned(times[-1])) < 0.3 and math.hypot(*final.vel_ned_mps) < 0.1


def test_a_mission_ending_in_land_lands_and_reports_the_land_item():
    items, times = dense_mission(end_command=21)
    flight = Flight(items)
    flight.fly(40.0, stop=lambda f: f.executive.complete)
    assert flight.executive.complete and flight.reached[-1] == len(items) - 1
    n, e, d = flight.sim.state.pos_ned_m
    assert flight.sim.landed and math.hypot(n - planned(times[-1])[0], e - planned(times[-1])[1]) < 0.3
