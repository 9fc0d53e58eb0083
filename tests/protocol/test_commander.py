"""Commander transitions, flown in process on a fake clock: the real vehicle, flight control and physics, no sockets."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.telemetry.messages import BUILDERS
from autopilot.types import Decision, Home
from sim.mavlink import FlightMode
from tests.autopilot_process import in_process_vehicle
from tests.protocol.test_commands import command_long, send, the_ack

pytestmark = pytest.mark.protocol

M = mavlink
STEP_US = 2000


class Clock:
    def __init__(self):
        self.now_us = 0


def fly(vehicle, clock, seconds, until=None):
    """Step the vehicle; stop early when until(vehicle) is true. Returns whether it became true."""
    for _ in range(int(seconds * 1e6 / STEP_US)):
        vehicle.step(clock.now_us)
        clock.now_us += STEP_US
        if until is not None and until(vehicle):
            vehicle.drain_outbox()
            return True
    vehicle.drain_outbox()
    return until is None


def height_m(vehicle):
    return vehicle.commander.home.pos_ned_m[2] - vehicle.sim.state.pos_ned_m[2]


def texts(vehicle):
    """Every event text so far, whether raised through MAVLink handling or by a direct commander call."""
    return [event.text for event in vehicle.drain_events() + vehicle.commander.drain_events()]


def settled(vehicle):
    return math.hypot(*vehicle.state.vel_ned_mps) < 0.1


def settled_at(target_ned_m):
    """A `fly(until=...)` condition: within 0.3 m of the target and at rest."""
    return lambda vehicle: math.dist(vehicle.state.pos_ned_m, target_ned_m) < 0.3 and settled(vehicle)


@pytest.fixture
def vehicle():
    return in_process_vehicle()


@pytest.fixture
def clock():
    return Clock()


def arm_and_take_off(vehicle, clock):
    assert vehicle.commander.arm(vehicle.landed, clock.now_us).accepted
    assert vehicle.commander.takeoff(None, vehicle.state, vehicle.landed, clock.now_us).accepted
    assert fly(vehicle, clock, 15.0, until=lambda v: v.commander.mode is FlightMode.LOITER)


def test_px4_custom_modes():
    assert FlightMode.LOITER.custom_mode == 50593792
    assert FlightMode.OFFBOARD.custom_mode == 393216
    assert FlightMode.from_px4(4, 5) is FlightMode.RTL
    assert FlightMode.from_px4(3, 1) is FlightMode.ORBIT  # PX4_CUSTOM_SUB_MODE_POSCTL_ORBIT
    assert FlightMode.from_px4(3, 2) is FlightMode.POSCTL
    assert FlightMode.ORBIT.custom_mode == (3 << 16) | (1 << 24)
    assert FlightMode.from_px4(4, 17) is None


def test_takeoff_climbs_to_mis_takeoff_alt_then_holds(vehicle, clock):
    vehicle.store.set("MIS_TAKEOFF_ALT", 3.0)
    arm_and_take_off(vehicle, clock)
    assert height_m(vehicle) == pytest.approx(3.0, abs=0.25)
    fly(vehicle, clock, 3.0)
    assert height_m(vehicle) == pytest.approx(3.0, abs=0.1)
    assert not vehicle.landed and vehicle.commander.armed
    assert "Takeoff complete, holding" in texts(vehicle)


def test_auto_disarm_without_takeoff_after_com_disarm_prflt(vehicle, clock):
    vehicle.store.set("COM_DISARM_PRFLT", 4.0)
    vehicle.commander.arm(vehicle.landed, 0)
    fly(vehicle, clock, 3.9)
    assert vehicle.commander.armed
    fly(vehicle, clock, 0.2)
    assert not vehicle.commander.armed
    assert "Disarmed automatically (no takeoff)" in texts(vehicle)


def test_land_then_auto_disarm_after_com_disarm_land(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    assert vehicle.commander.land(vehicle.state, clock.now_us).accepted
    assert fly(vehicle, clock, 15.0, until=lambda v: v.landed)
    assert vehicle.commander.armed
    assert fly(vehicle, clock, 3.0, until=lambda v: not v.commander.armed)
    assert vehicle.commander.mode is FlightMode.LOITER
    assert "Disarmed automatically (landed)" in texts(vehicle)


def test_disarm_in_flight_is_refused_unless_forced(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    refused = vehicle.commander.disarm(vehicle.landed, clock.now_us)
    assert refused.result == M.MAV_RESULT_TEMPORARILY_REJECTED and vehicle.commander.armed
    assert vehicle.commander.disarm(vehicle.landed, clock.now_us, force=True).accepted
    assert not vehicle.commander.armed


def test_arming_in_flight_or_in_rtl_is_refused_with_a_reason(vehicle, clock):
    vehicle.commander.mode = FlightMode.RTL
    decision = vehicle.commander.arm(True, 0)
    assert decision.result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert decision.reason == "Arming denied: arming is not possible in RTL: switch to LOITER first"
    assert decision.reason in texts(vehicle)


def test_rtl_returns_along_the_flown_path_and_lands_at_home(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    n0, e0, d0 = vehicle.state.pos_ned_m
    # An L-shaped outbound flight: the way back must retrace it, not cut the corner.
    for target in ((n0 + 8.0, e0, d0), (n0 + 8.0, e0 + 8.0, d0)):
        vehicle.commander.reposition(target, math.nan, vehicle.state, vehicle.landed, clock.now_us)
        assert fly(vehicle, clock, 20.0, until=settled_at(target))
    assert vehicle.commander.return_home(vehicle.state, vehicle.landed, clock.now_us).accepted
    corner_cut = []

    def landed_and_check(v):
        n, e, _ = v.state.pos_ned_m
        corner_cut.append(min(abs(n - (n0 + 8.0)), abs(e - e0)))  # distance to the flown L
        return v.landed
    assert fly(vehicle, clock, 60.0, until=landed_and_check)
    assert max(corner_cut) < 0.6
    home_n, home_e, _ = vehicle.commander.home.pos_ned_m
    assert math.hypot(vehicle.state.pos_ned_m[0] - home_n, vehicle.state.pos_ned_m[1] - home_e) < 0.5
    assert any(t.startswith("RTL: returning along the flown path") for t in texts(vehicle))


def test_rtl_without_a_usable_trail_climbs_and_returns_direct(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    n, e, _ = vehicle.state.pos_ned_m
    vehicle.set_home(Home((n + 6.0, e, vehicle.commander.home.pos_ned_m[2]), 0.0))
    vehicle.store.set("RTL_RETURN_ALT", 4.0)
    vehicle.commander.return_home(vehicle.state, vehicle.landed, clock.now_us)
    assert any("no usable breadcrumb trail" in t for t in texts(vehicle))
    assert fly(vehicle, clock, 10.0, until=lambda v: height_m(v) > 3.8)
    assert fly(vehicle, clock, 60.0, until=lambda v: v.landed)
    assert vehicle.state.pos_ned_m[0] == pytest.approx(n + 6.0, abs=0.5)


class Source:
    def __init__(self, refusal=None, setpoint=None):
        self.refusal, self.sp = refusal, setpoint

    def engage_refusal(self, now_us):
        return self.refusal

    def setpoint(self, state, now_us):
        return self.sp


def test_mission_and_offboard_need_a_willing_source(vehicle, clock):
    c = vehicle.commander
    denied = c.set_mode(FlightMode.OFFBOARD, vehicle.state, True, 0)
    assert denied == Decision(M.MAV_RESULT_TEMPORARILY_REJECTED, "OFFBOARD denied: not available in this autopilot yet")
    vehicle.attach_offboard(Source(refusal="no setpoint stream"))
    assert c.set_mode(FlightMode.OFFBOARD, vehicle.state, True, 0).reason == "OFFBOARD denied: no setpoint stream"
    assert c.mode is FlightMode.LOITER


def test_a_lost_source_fails_safe_to_loiter(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    assert fly(vehicle, clock, 5.0, until=settled)
    pos = vehicle.state.pos_ned_m
    source = Source(setpoint=TrajectorySetpoint.hold((pos[0] + 1.0, pos[1], pos[2])))
    vehicle.attach_offboard(source)
    assert vehicle.commander.set_mode(FlightMode.OFFBOARD, vehicle.state, False, clock.now_us).accepted
    fly(vehicle, clock, 3.0)
    assert vehicle.state.pos_ned_m[0] == pytest.approx(pos[0] + 1.0, abs=0.15)
    source.sp = None
    fly(vehicle, clock, 0.1)
    assert vehicle.commander.mode is FlightMode.LOITER
    assert "Failsafe activated: offboard setpoints lost (Hold)" in texts(vehicle)  # COM_OBL_RC_ACT 0


def test_arm_command_through_mavlink_names_the_prearm_failure(vehicle, clock):
    vehicle.commander.mode = FlightMode.LAND
    out = send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    assert the_ack(out).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    chunks = [m for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_STATUSTEXT]
    assert len({m.id for m in chunks}) == 1 and [m.chunk_seq for m in chunks] == list(range(len(chunks)))
    text = "".join(m.text for m in chunks)
    assert text.startswith("Arming denied: arming is not possible in LAND")



def gcs_heartbeat():
    from tests.autopilot_process import over_the_wire

    return over_the_wire(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3), 255, 190)


def test_data_link_loss_runs_nav_dll_act_once_after_com_dl_loss_t(vehicle, clock):
    vehicle.store.set("NAV_DLL_ACT", 3)  # land
    vehicle.store.set("COM_DL_LOSS_T", 5.0)
    vehicle.store.set("COM_FAIL_ACT_T", 0.0)
    vehicle.handle(0, gcs_heartbeat(), clock.now_us)  # NAV_DLL_ACT set: arming needs a GCS link
    arm_and_take_off(vehicle, clock)
    vehicle.handle(0, gcs_heartbeat(), clock.now_us)
    fly(vehicle, clock, 4.5)
    assert vehicle.commander.mode is FlightMode.LOITER
    assert fly(vehicle, clock, 1.0, until=lambda v: v.commander.mode is FlightMode.LAND)
    assert "Failsafe activated: data link lost (Land)" in texts(vehicle)
    vehicle.handle(0, gcs_heartbeat(), clock.now_us)
    fly(vehicle, clock, 0.1)
    assert "Data link regained" in texts(vehicle)


def test_a_crash_is_announced_and_disarms(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    vehicle.commander.disarm(False, clock.now_us, force=True)
    assert fly(vehicle, clock, 5.0, until=lambda v: v.sim.crash is not None)
    fly(vehicle, clock, 0.1)
    events = texts(vehicle)
    assert any(t.startswith("Crash: the vehicle hit") for t in events)
    heartbeat = BUILDERS[M.MAVLINK_MSG_ID_HEARTBEAT](vehicle._snapshot())
    assert heartbeat.system_status == M.MAV_STATE_EMERGENCY
    assert (
        vehicle.commander.arm(vehicle.landed, clock.now_us).reason
        == "Arming denied: vehicle crashed: restart the autopilot"
    )


def fly_out_around_the_cube():
    """open.txt has a floating cube at ENU x 8-10, y 8-10, z 1-3 and the start at ENU (5, 5): fly north,
    then east, so that the straight way home crosses the cube."""
    from sim.world import load_map
    from tests.conftest import SHIPPED_MAPS_DIR

    vehicle = in_process_vehicle(spawn_ned_m=(5.0, 5.0, -0.25), world=load_map(SHIPPED_MAPS_DIR / "open.txt"))
    clock = Clock()
    vehicle.store.set("MIS_TAKEOFF_ALT", 2.0)
    arm_and_take_off(vehicle, clock)
    d = vehicle.state.pos_ned_m[2]
    for target in ((12.0, 5.0, d), (12.0, 12.0, d)):
        vehicle.commander.reposition(target, math.nan, vehicle.state, vehicle.landed, clock.now_us)
        assert fly(vehicle, clock, 30.0, until=settled_at(target))
    return vehicle, clock


def test_the_straight_way_home_in_that_map_crashes():
    vehicle, clock = fly_out_around_the_cube()
    home = vehicle.commander.home.pos_ned_m
    vehicle.commander.reposition(
        (home[0], home[1], vehicle.state.pos_ned_m[2]), math.nan, vehicle.state, False, clock.now_us
    )
    assert fly(vehicle, clock, 30.0, until=lambda v: v.sim.crash is not None)


def test_rtl_in_a_cluttered_map_goes_around_the_obstacle_a_straight_line_would_hit():
    vehicle, clock = fly_out_around_the_cube()
    assert vehicle.commander.return_home(vehicle.state, vehicle.landed, clock.now_us).accepted
    assert fly(vehicle, clock, 60.0, until=lambda v: v.landed or v.sim.crash is not None)
    assert vehicle.sim.crash is None
    assert math.hypot(vehicle.state.pos_ned_m[0] - 5.0, vehicle.state.pos_ned_m[1] - 5.0) < 0.5
