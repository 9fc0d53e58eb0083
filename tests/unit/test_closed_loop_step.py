"""A position step that also turns the heading, as MAVSDK's offboard example sends one, flown on the estimate.

The tello's rotors have little differential authority and yaw gets only what roll and pitch leave
over: with PX4's generic limits a 5 m step with a 90 deg turn saturated the mixer and the position
loop spiralled out (14 m off after 12 s). Its preset's limits keep every such step settled.
"""

import math

import pytest

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.flight_control import FlightControl
from autopilot.params import ParamStore
from sim.frames import quat_rotate
from sim.quadrotor import PHYSICS_DT_US, QuadrotorSim, load_vehicle
from tools.world_in_the_loop import WorldInTheLoop

pytestmark = pytest.mark.unit

NAN = math.nan
START_NED_M = (0.0, 0.0, -5.0)
TARGET_NED_M = (5.0, 0.0, -5.0)
STEP_AT_S, SETTLED_BY_S, END_S = 1.0, 10.0, 14.0


def fly_step(preset: str, yaw_deg: float, seed: int) -> tuple[float, float]:
    """The largest distance from the target once settled (m) and the largest tilt over the flight (deg)."""
    vehicle = load_vehicle(preset)
    sim = QuadrotorSim(vehicle, None, START_NED_M)
    control = FlightControl(ParamStore.default(vehicle), vehicle)
    observer = WorldInTheLoop(vehicle, START_NED_M, seed)
    unset = (NAN, NAN, NAN)
    hold = TrajectorySetpoint(START_NED_M, unset, unset, 0.0, NAN)
    step = TrajectorySetpoint(TARGET_NED_M, unset, unset, math.radians(yaw_deg), NAN)
    dt_s = PHYSICS_DT_US * 1e-6
    settled_error_m, tilt_deg = 0.0, 0.0
    for i in range(round(END_S / dt_s)):
        t_s = i * dt_s
        setpoint = hold if t_s < STEP_AT_S else step
        sim.step(control.update(observer.observe(sim), setpoint, sim.time_us), dt_s)
        assert sim.crash is None
        up = quat_rotate(sim.state.q_wxyz, (0.0, 0.0, -1.0))
        tilt_deg = max(tilt_deg, math.degrees(math.acos(max(-1.0, min(1.0, -up[2])))))
        if t_s >= SETTLED_BY_S:
            settled_error_m = max(settled_error_m, math.dist(sim.state.pos_ned_m, TARGET_NED_M))
    return settled_error_m, tilt_deg


@pytest.mark.parametrize("yaw_deg", [45.0, 90.0, 180.0])
@pytest.mark.parametrize("seed", [0, 1])
def test_a_step_with_a_turn_settles_on_the_tello(yaw_deg: float, seed: int) -> None:
    settled_error_m, tilt_deg = fly_step("tello", yaw_deg, seed)
    assert settled_error_m < 0.3
    assert tilt_deg < 30.0


def test_the_x500_settles_the_same_step() -> None:
    settled_error_m, _ = fly_step("x500", 90.0, 0)
    assert settled_error_m < 0.3
