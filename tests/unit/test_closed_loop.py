"""The whole cascade flying the simulated vehicle: hover, steps, trajectories, takeoff and landing, live gains."""

import math

import pytest

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.flight_control import POSITION_LOOP_HZ, FlightControl
from autopilot.land_detector import LandDetector
from autopilot.params import ParamStore
from autopilot.params.tables.control import GAIN_PRESET_PAPER
from sim.quadrotor import PHYSICS_DT_US, QuadrotorSim, load_vehicle
from tools.closed_loop import climbing_helix, figure_eight, track

pytestmark = pytest.mark.unit

DT_S = PHYSICS_DT_US * 1e-6


class Flight:
    """A vehicle and its controller, stepped together on simulated time."""

    def __init__(self, preset: str = "tello", spawn_ned_m=(0.0, 0.0, -2.0), store: ParamStore | None = None):
        self.vehicle = load_vehicle(preset)
        self.store = store or ParamStore.default(self.vehicle)
        self.sim = QuadrotorSim(self.vehicle, None, spawn_ned_m)
        self.control = FlightControl(self.store, self.vehicle)

    def fly(self, setpoint: TrajectorySetpoint, seconds: float, watch=None) -> None:
        for _ in range(round(seconds / DT_S)):
            self.sim.step(self.control.update(self.sim.state, setpoint, self.sim.time_us), DT_S)
            if watch is not None:
                watch(self.sim.state)


@pytest.mark.parametrize("preset", ["tello", "x500"])
def test_hover_holds_within_2_cm_after_settling(preset):
    flight = Flight(preset)
    hold = TrajectorySetpoint.hold((0.0, 0.0, -2.0), 0.0)
    flight.fly(hold, 5.0)
    errors = []
    flight.fly(hold, 3.0, lambda s: errors.append(math.dist(s.pos_ned_m, (0.0, 0.0, -2.0))))
    assert max(errors) < 0.02


@pytest.mark.parametrize("preset", ["tello", "x500"])
@pytest.mark.parametrize("axis, step_m", [(0, 1.0), (1, -1.0), (2, -1.0)])
def test_a_1_m_step_settles_with_at_most_20_percent_overshoot(preset, axis, step_m):
    flight = Flight(preset)
    flight.fly(TrajectorySetpoint.hold((0.0, 0.0, -2.0), 0.0), 3.0)
    target = [0.0, 0.0, -2.0]
    target[axis] += step_m
    start = flight.sim.state.pos_ned_m[axis]
    progress = []
    flight.fly(TrajectorySetpoint.hold(tuple(target), 0.0), 6.0,
               lambda s: progress.append((s.pos_ned_m[axis] - start) / step_m))
    assert max(progress) <= 1.2
    assert all(abs(p - 1.0) < 0.05 for p in progress[-round(1.0 / DT_S):])  # settled in the last second


@pytest.mark.parametrize("preset", ["tello", "x500"])
@pytest.mark.parametrize("make_reference", [figure_eight, climbing_helix], ids=["figure_eight", "helix"])
def test_tracks_2_mps_trajectories_within_the_targets(preset, make_reference):
    vehicle = load_vehicle(preset)
    result = track(make_reference(speed_mps=2.0, acc_mps2=1.0), vehicle, ParamStore.default(vehicle))
    assert not result.crashed
    assert result.rms_error_m <= 0.10
    assert result.max_error_m <= 0.30


def test_the_paper_preset_flies_the_paper_gains():
    vehicle = load_vehicle("tello")
    store = ParamStore.default(vehicle)
    store.set("MPC_XY_P", 2.0)  # ignored under the paper preset
    store.set("TH_GAIN_PRESET", GAIN_PRESET_PAPER)
    paper = track(figure_eight(), vehicle, store)
    tuned = track(figure_eight(), vehicle, ParamStore.default(vehicle))
    assert not paper.crashed
    # The paper's slow attitude loop (tau 0.8 s) lags the reference; the tuned gains track it.
    assert paper.rms_error_m > 3.0 * tuned.rms_error_m


def test_a_reference_has_the_requested_peak_speed_and_acceleration():
    for reference in (figure_eight(), climbing_helix()):
        samples = [reference.setpoint(i * 0.01) for i in range(round(reference.duration_s / 0.01))]
        speeds = [math.hypot(*s.vel_ned_mps) for s in samples]
        accels = [math.hypot(*s.acc_ned_mps2) for s in samples]
        assert max(speeds) == pytest.approx(2.0, abs=0.01)
        assert max(accels) <= 1.05


def test_a_parameter_change_takes_effect_on_the_next_control_step():
    flight = Flight()
    away = TrajectorySetpoint.hold((0.5, 0.0, -2.0), 0.0)
    period_us = 1_000_000 // POSITION_LOOP_HZ
    state = flight.sim.state
    flight.control.update(state, away, 0)
    before = flight.control.snapshot.vel_sp_ned_mps[0]
    flight.store.set("MPC_XY_P", 2.0 * flight.store.get("MPC_XY_P"))
    flight.control.update(state, away, period_us)  # the position loop's next run
    after = flight.control.snapshot.vel_sp_ned_mps[0]
    assert after == pytest.approx(2.0 * before)
    torque_before = flight.control.update(state, away, period_us + PHYSICS_DT_US)
    flight.store.set("MC_PITCHRATE_P", 0.0)
    flight.store.set("MC_PITCHRATE_D", 0.0)
    flight.control.update(state, away, period_us + 2 * PHYSICS_DT_US)  # the rate loop runs every step
    assert flight.control.snapshot.torque_norm_frd[1] == 0.0 != torque_before


def test_takes_off_and_lands_with_velocity_setpoints_and_the_land_detector_agrees():
    flight = Flight(spawn_ned_m=(0.0, 0.0, -0.25))
    detector = LandDetector(flight.store, flight.vehicle)
    assert flight.sim.landed and detector.state.landed
    climb = TrajectorySetpoint(vel_ned_mps=(0.0, 0.0, -1.0), yaw_rad=0.0)
    flight.fly(climb, 2.0)
    assert not flight.sim.landed and -flight.sim.state.pos_ned_m[2] > 1.5
    descend = TrajectorySetpoint(pos_ned_m=(0.0, 0.0, math.nan), vel_ned_mps=(0.0, 0.0, 0.7), yaw_rad=0.0)
    flight.fly(TrajectorySetpoint.hold(flight.sim.state.pos_ned_m, 0.0), 1.0)
    touchdown_us, detected_us = [], []

    def watch(state):
        if flight.sim.landed and not touchdown_us:
            touchdown_us.append(state.time_us)
        if detector.update(state, flight.control.snapshot.thrust_norm, 0.5, state.time_us).landed and not detected_us:
            detected_us.append(state.time_us)

    detector.reset(landed=False)
    flight.fly(descend, 6.0, watch)
    assert flight.sim.landed and flight.sim.crash is None
    assert touchdown_us and detected_us
    # Landed once the trigger time (1 s) has passed at rest on the ground.
    assert 1_000_000 <= detected_us[0] - touchdown_us[0] <= 1_100_000
    assert abs(flight.sim.state.pos_ned_m[0]) < 0.05 and abs(flight.sim.state.pos_ned_m[1]) < 0.05
