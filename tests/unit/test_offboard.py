"""OffboardInput: type_mask and frame handling, the 2 Hz engage rule and COM_OF_LOSS_T stream loss."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.geometry import MissionFrames
from autopilot.offboard import OffboardInput
from autopilot.params import ParamStore
from sim.frames import quat_from_euler
from sim.geodesy import DEFAULT_HOME, LocalProjection
from sim.quadrotor import QuadState
from tests.autopilot_process import over_the_wire

pytestmark = pytest.mark.unit

HOME_ALT_M = DEFAULT_HOME[2] + 0.25
FRAMES = MissionFrames(LocalProjection(*DEFAULT_HOME), HOME_ALT_M)


def local(mask, frame=mavlink.MAV_FRAME_LOCAL_NED, pos=(1.0, 2.0, -3.0), vel=(0.5, -0.5, 0.1), acc=(0.2, 0.3, -0.1),
          yaw=0.7, yaw_rate=0.1, target=(1, 1)):
    return over_the_wire(mavlink.MAVLink_set_position_target_local_ned_message(
        0, *target, frame, mask, *pos, *vel, *acc, yaw, yaw_rate))


def new_input() -> OffboardInput:
    return OffboardInput(1, 1, FRAMES, ParamStore.default())


def state(yaw_rad=0.0) -> QuadState:
    return QuadState(0, (0.0, 0.0, -2.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), quat_from_euler(0.0, 0.0, yaw_rad),
                     (0.0, 0.0, 0.0), (0.5,) * 4)


def nan_pattern(values) -> list[bool]:
    return [math.isnan(v) for v in values]


def test_mavsdk_set_position_ned_gives_position_and_yaw_only():
    offboard = new_input()
    offboard.on_message(local(2552), 0)
    sp = offboard.setpoint(state(), 10)
    assert sp.pos_ned_m == pytest.approx((1.0, 2.0, -3.0)) and sp.yaw_rad == pytest.approx(0.7)
    assert nan_pattern(sp.vel_ned_mps + sp.acc_ned_mps2) == [True] * 6 and math.isnan(sp.yawspeed_radps)


def test_position_velocity_and_acceleration_together_are_all_used():
    offboard = new_input()
    offboard.on_message(local(2048), 0)
    sp = offboard.setpoint(state(), 10)
    assert sp.pos_ned_m == pytest.approx((1.0, 2.0, -3.0))
    assert sp.vel_ned_mps == pytest.approx((0.5, -0.5, 0.1)) and sp.acc_ned_mps2 == pytest.approx((0.2, 0.3, -0.1))


def test_velocity_only_leaves_position_uncontrolled():
    offboard = new_input()
    offboard.on_message(local(2503), 0)
    sp = offboard.setpoint(state(), 10)
    assert nan_pattern(sp.pos_ned_m) == [True] * 3 and sp.vel_ned_mps == pytest.approx((0.5, -0.5, 0.1))


def test_body_ned_velocity_turns_with_the_vehicle_yaw():
    offboard = new_input()
    offboard.on_message(local(1479, frame=mavlink.MAV_FRAME_BODY_NED, vel=(1.0, 0.0, 0.0)), 0)
    sp = offboard.setpoint(state(yaw_rad=math.pi / 2), 10)
    assert sp.vel_ned_mps == pytest.approx((0.0, 1.0, 0.0), abs=1e-9) and nan_pattern(sp.pos_ned_m) == [True] * 3
    assert sp.yawspeed_radps == pytest.approx(0.1)


def test_global_int_relative_altitude_is_converted_to_local_ned():
    offboard = new_input()
    lat, lon, _ = FRAMES.projection.to_global(10.0, -5.0, 0.0)
    msg = over_the_wire(mavlink.MAVLink_set_position_target_global_int_message(
        0, 1, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 2552, round(lat * 1e7), round(lon * 1e7), 2.0,
        0, 0, 0, 0, 0, 0, 0.0, 0.0))
    offboard.on_message(msg, 0)
    sp = offboard.setpoint(state(), 10)
    assert sp.pos_ned_m == pytest.approx((10.0, -5.0, -2.25), abs=0.02)


@pytest.mark.parametrize("msg", [
    local(2048 | 512),                                    # FORCE with an acceleration
    local(2552, frame=mavlink.MAV_FRAME_LOCAL_ENU),        # a frame PX4 refuses
    local(2552, pos=(math.inf, 0.0, 0.0)),
])
def test_unusable_setpoints_are_counted_and_change_nothing(msg):
    offboard = new_input()
    offboard.on_message(local(2552), 0)
    offboard.on_message(msg, 5)
    assert offboard.rejected == 1 and offboard.setpoint(state(), 10).pos_ned_m == pytest.approx((1.0, 2.0, -3.0))


def test_setpoints_for_another_vehicle_are_ignored():
    offboard = new_input()
    offboard.on_message(local(2552, target=(2, 1)), 0)
    assert offboard.setpoint(state(), 10) is None and offboard.rejected == 0


def test_engaging_needs_a_stream_faster_than_2_hz():
    offboard = new_input()
    assert "no offboard setpoints" in offboard.engage_refusal(0)
    offboard.on_message(local(2552), 1_000_000)
    assert offboard.engage_refusal(1_400_000) is None
    assert "too slow" in offboard.engage_refusal(1_500_000)


def test_a_stream_silent_for_com_of_loss_t_is_lost():
    offboard = new_input()
    offboard.on_message(local(2552), 0)
    assert offboard.setpoint(state(), 1_000_000) is not None
    assert offboard.setpoint(state(), 1_000_001) is None


def test_a_position_outside_the_world_is_rejected_counted_and_said_once_per_run():
    from autopilot.flight_area import FlightArea
    from autopilot.mission.geometry import NedBox

    area = FlightArea(NedBox((-5.0, -5.0, -10.0), (5.0, 5.0, 0.0)))
    offboard = OffboardInput(1, 1, FRAMES, ParamStore.default(), area)
    assert offboard.on_message(local(2552), 0) == []
    said = offboard.on_message(local(2552, pos=(1.0, 8.0, -3.0)), 10)
    assert {m.get_type() for m in said} == {"STATUSTEXT"}
    assert "3.0 m beyond the world's east edge" in "".join(m.text for m in said)
    assert offboard.on_message(local(2552, pos=(1.0, 9.0, -3.0)), 20) == []  # once per run of refusals
    assert offboard.rejected == 2
    assert offboard.setpoint(state(), 30).pos_ned_m == pytest.approx((1.0, 2.0, -3.0))  # still the last usable one
    offboard.on_message(local(2552), 40)
    assert offboard.on_message(local(2552, pos=(1.0, 2.0, -12.0)), 50)  # a new run is said again
