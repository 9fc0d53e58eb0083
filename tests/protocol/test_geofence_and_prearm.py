"""The geofence and the health pre-arm checks on the in-process vehicle (fake clock): targets beyond the fence are
refused, a breach is caught (before the fence with GF_PREDICT) and flown as GF_ACTION says, and arming is refused
with "Preflight Fail: <reason>" for each failed check."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.health_inputs import HealthInputs
from sim.mavlink import DEG_E7, FlightMode, MavBatteryChargeState, MavCmd, MavFrame, MavMissionType, MissionItem
from tests.autopilot_process import in_process_vehicle, pin_health
from tests.protocol.test_commander import Clock, arm_and_take_off, fly, texts
from tests.protocol.test_commands import command_int, command_long, send, the_ack

pytestmark = pytest.mark.protocol

M = mavlink


def reposition(vehicle, clock, north_m, east_m=0.0):
    """DO_REPOSITION to (north, east) from the map origin at the present altitude, as MAVSDK's goto sends it."""
    lat, lon, _ = vehicle.origin.to_global(north_m, east_m, 0.0)
    msg = command_int(M.MAV_CMD_DO_REPOSITION, M.MAV_FRAME_GLOBAL, -1.0, 1.0, 0.0, math.nan,
                      round(lat * DEG_E7), round(lon * DEG_E7), math.nan)
    return the_ack(send(vehicle, msg, clock.now_us))


def fence_items(vehicle, zones):
    """Fence items as QGC uploads them: zones are ("polygon", inclusion, [(n, e), ...]) or
    ("circle", inclusion, (n, e), radius_m)."""
    items = []

    def item(command, param1, n, e):
        lat, lon, _ = vehicle.origin.to_global(n, e, 0.0)
        items.append(MissionItem(len(items), MavFrame.GLOBAL, command, 0, 1, param1, 0.0, 0.0, 0.0,
                                 round(lat * DEG_E7), round(lon * DEG_E7), 0.0, MavMissionType.FENCE))

    for zone in zones:
        if zone[0] == "polygon":
            _, inclusion, vertices = zone
            command = (MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION if inclusion
                       else MavCmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
            for n, e in vertices:
                item(command, float(len(vertices)), n, e)
        else:
            _, inclusion, (n, e), radius = zone
            item(MavCmd.NAV_FENCE_CIRCLE_INCLUSION if inclusion else MavCmd.NAV_FENCE_CIRCLE_EXCLUSION, radius, n, e)
    vehicle.fence_store.replace(tuple(items))


SQUARE_15 = ("polygon", True, [(-15.0, -15.0), (15.0, -15.0), (15.0, 15.0), (-15.0, 15.0)])


def north_of_home(vehicle):
    return vehicle.sim.state.pos_ned_m[0] - vehicle.commander.home.pos_ned_m[0]


# ----- targets ---------------------------------------------------------------------------------------------


def test_a_target_beyond_gf_max_hor_dist_is_denied_and_one_inside_flown():
    vehicle, clock = in_process_vehicle(), Clock()
    vehicle.store.set("GF_MAX_HOR_DIST", 10.0)
    arm_and_take_off(vehicle, clock)
    ack = reposition(vehicle, clock, 15.0)
    assert ack.result == M.MAV_RESULT_DENIED
    assert "Reposition denied: the target is 5.0 m beyond GF_MAX_HOR_DIST (10 m from home)" in texts(vehicle)
    assert reposition(vehicle, clock, 5.0).result == M.MAV_RESULT_ACCEPTED


def test_targets_in_an_exclusion_zone_or_outside_the_inclusion_polygon_are_denied():
    vehicle, clock = in_process_vehicle(), Clock()
    fence_items(vehicle, [SQUARE_15, ("circle", False, (8.0, 0.0), 2.0)])
    arm_and_take_off(vehicle, clock)
    assert reposition(vehicle, clock, 8.0, 1.0).result == M.MAV_RESULT_DENIED
    assert reposition(vehicle, clock, 20.0).result == M.MAV_RESULT_DENIED
    assert reposition(vehicle, clock, 0.0, 10.0).result == M.MAV_RESULT_ACCEPTED
    events = texts(vehicle)
    assert "Reposition denied: the target is inside an exclusion zone of the uploaded fence" in events
    assert "Reposition denied: the target is outside the uploaded fence's inclusion zones" in events


# ----- breaches --------------------------------------------------------------------------------------------


def fly_north_into(limit_m, **params):
    """Cruise north at 3 m/s towards 30 m, the fence (GF_MAX_HOR_DIST = limit_m) set once under way."""
    vehicle, clock = in_process_vehicle(), Clock()
    for name, value in params.items():
        vehicle.store.set(name, value)
    arm_and_take_off(vehicle, clock)
    assert reposition(vehicle, clock, 30.0).result == M.MAV_RESULT_ACCEPTED
    fly(vehicle, clock, 2.0)
    vehicle.store.set("GF_MAX_HOR_DIST", limit_m)
    texts(vehicle)
    trigger = {}

    def track(v):
        if v.commander.failsafe and "at" not in trigger:
            trigger["at"] = north_of_home(v)
        trigger["max"] = max(trigger.get("max", 0.0), north_of_home(v))
        return False

    fly(vehicle, clock, 8.0, until=track)
    return vehicle, trigger


def test_gf_predict_holds_before_the_fence():
    vehicle, trigger = fly_north_into(15.0)
    assert trigger["at"] < 15.0 and trigger["max"] < 15.0
    assert trigger["max"] > 12.0  # not absurdly early: about a stopping distance short
    assert vehicle.commander.mode is FlightMode.LOITER
    assert any(t.startswith("Failsafe activated: Geofence breached: ") and t.endswith("(Hold)") for t in texts(vehicle))


def test_without_prediction_the_breach_is_caught_within_a_tick_of_crossing():
    vehicle, trigger = fly_north_into(15.0, GF_PREDICT=0, GF_ACTION=3, COM_FAIL_ACT_T=0.0)
    assert 15.0 <= trigger["at"] < 15.0 + 3.0 * 0.02 + 0.05  # one 50 Hz tick at 3 m/s
    assert trigger["max"] < 15.0 + 5.0
    assert vehicle.commander.mode is FlightMode.RTL


def test_a_fence_uploaded_in_flight_applies_at_once():
    vehicle, clock = in_process_vehicle(), Clock()
    arm_and_take_off(vehicle, clock)
    texts(vehicle)
    fence_items(vehicle, [("polygon", True, [(20.0, 20.0), (30.0, 20.0), (30.0, 30.0), (20.0, 30.0)])])
    fly(vehicle, clock, 0.1)
    assert vehicle.commander.failsafe
    assert "Failsafe activated: Geofence breached: outside the uploaded fence's inclusion zones (Hold)" \
        in texts(vehicle)


# ----- pre-arm ---------------------------------------------------------------------------------------------


def arm_refusal(vehicle, clock):
    """The ACK result and the CRITICAL STATUSTEXT of an ARM over MAVLink."""
    fly(vehicle, clock, 0.1)
    out = send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1), clock.now_us)
    text = [m for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_STATUSTEXT]
    assert all(m.severity == M.MAV_SEVERITY_CRITICAL for m in text)
    return the_ack(out).result, "".join(m.text for m in text)


@pytest.mark.parametrize(("health", "params", "reason"), [
    (HealthInputs(horizontal_position_valid=False), {}, "No valid position estimate"),
    (HealthInputs(battery_warning=MavBatteryChargeState.CRITICAL, battery_remaining_frac=0.06), {},
     "Battery level critical: charge it before flight"),
    (HealthInputs(battery_remaining_frac=0.3), {"COM_ARM_BAT_MIN": 0.5}, "Battery 30% is below COM_ARM_BAT_MIN (50%)"),
    (HealthInputs(failed_sensors=("GPS",)), {}, "GPS failed"),
    (HealthInputs(), {"NAV_DLL_ACT": 2}, "No connection to the ground control station"),
])
def test_arming_is_refused_for_each_failed_health_check(health, params, reason):
    vehicle, clock = in_process_vehicle(), Clock()
    for name, value in params.items():
        vehicle.store.set(name, value)
    pin_health(vehicle, health)
    result, text = arm_refusal(vehicle, clock)
    assert result == M.MAV_RESULT_TEMPORARILY_REJECTED and text == f"Preflight Fail: {reason}"
    fly(vehicle, clock, 10.0)
    assert not vehicle.commander.armed


def test_arming_is_refused_outside_the_fence_and_for_a_mission_that_leaves_it():
    vehicle, clock = in_process_vehicle(), Clock()
    fence_items(vehicle, [("polygon", True, [(20.0, 20.0), (30.0, 20.0), (30.0, 30.0), (20.0, 30.0)])])
    assert arm_refusal(vehicle, clock)[1] == \
        "Preflight Fail: Vehicle outside geofence: outside the uploaded fence's inclusion zones"
    vehicle.fence_store.clear()
    vehicle.store.set("GF_MAX_HOR_DIST", 20.0)
    vehicle.commander.preflight.mission_positions = lambda: [(1, (5.0, 0.0, -3.0)), (2, (25.0, 0.0, -3.0))]
    assert arm_refusal(vehicle, clock)[1] == \
        "Preflight Fail: Mission item 2 outside geofence: 5.0 m beyond GF_MAX_HOR_DIST (20 m from home)"
    vehicle.store.set("GF_MAX_HOR_DIST", 30.0)
    assert vehicle.commander.arm(vehicle.landed, clock.now_us).accepted


def test_a_mission_leaving_the_fence_is_not_started_in_flight():
    from tests.protocol.test_mission_vehicle import Wired, local

    w = Wired()
    w.vehicle.commander.preflight.mission_positions = w.vehicle._mission.positions  # not the upload check
    assert w.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == M.MAV_RESULT_ACCEPTED
    assert w.command(M.MAV_CMD_NAV_TAKEOFF, *[math.nan] * 7) == M.MAV_RESULT_ACCEPTED
    w.run(6.0)
    w.vehicle.store.set("GF_MAX_HOR_DIST", 10.0)
    w.upload([local(0, M.MAV_CMD_NAV_WAYPOINT, n=3.0, d=-3.0), local(1, M.MAV_CMD_NAV_WAYPOINT, n=15.0, d=-3.0)])
    assert w.command(M.MAV_CMD_MISSION_START, 0.0, 0.0) != M.MAV_RESULT_ACCEPTED
    assert w.vehicle.commander.mode is FlightMode.LOITER
    assert any(m.get_type() == "STATUSTEXT" and m.text.startswith("MISSION denied: Mission item 1 outside ge")
               for m in w.sent)


def test_out_of_range_failsafe_parameters_are_refused_with_the_old_value_echoed():
    vehicle = in_process_vehicle()
    for name, bad in (("NAV_DLL_ACT", 7), ("COM_DL_LOSS_T", 2.0), ("GF_ACTION", 6), ("COM_LOW_BAT_ACT", 4),
                      ("COM_OBL_RC_ACT", 8), ("COM_ARM_BAT_MIN", 0.95), ("GF_MAX_HOR_DIST", -1.0)):
        old = vehicle.store.get(name)
        param_type = M.MAV_PARAM_TYPE_INT32 if isinstance(old, int) else M.MAV_PARAM_TYPE_REAL32
        out = send(vehicle, _param_set(name, bad, param_type))
        echoes = [m for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_PARAM_VALUE]
        assert echoes and vehicle.store.get(name) == old, name
        assert _param_value(echoes[0]) == old, name


def _param_set(name, value, param_type):
    import struct

    from tests.autopilot_process import over_the_wire

    raw = struct.unpack("<f", struct.pack("<i", int(value)))[0] if param_type == M.MAV_PARAM_TYPE_INT32 else value
    return over_the_wire(M.MAVLink_param_set_message(1, 1, name.encode(), raw, param_type))


def _param_value(msg):
    import struct

    if msg.param_type == M.MAV_PARAM_TYPE_INT32:
        return struct.unpack("<i", struct.pack("<f", msg.param_value))[0]
    return msg.param_value


def test_offboard_setpoints_and_orbits_beyond_the_fence_are_refused():
    from autopilot.mission.geometry import MissionFrames
    from autopilot.offboard import OffboardInput

    vehicle, clock = in_process_vehicle(), Clock()
    frames = MissionFrames(vehicle.origin, vehicle.origin.ref_alt_m - vehicle.commander.home.pos_ned_m[2])
    offboard = OffboardInput(1, 1, frames, vehicle.store, vehicle.geofence)
    vehicle.attach_offboard(offboard)
    vehicle.store.set("GF_MAX_HOR_DIST", 10.0)
    arm_and_take_off(vehicle, clock)
    texts(vehicle)
    target = M.MAVLink_set_position_target_local_ned_message(0, 1, 1, M.MAV_FRAME_LOCAL_NED, 0b110111111000,
                                                             20.0, 0.0, -3.0, 0, 0, 0, 0, 0, 0, 0, 0)
    from tests.autopilot_process import over_the_wire

    out = send(vehicle, over_the_wire(target), clock.now_us)
    assert offboard.rejected == 1
    assert any(m.get_msgId() == M.MAVLINK_MSG_ID_STATUSTEXT and m.text.startswith("Offboard setpoint rejected")
               for _, m in out)
    lat, lon, _ = vehicle.origin.to_global(5.0, 0.0, 0.0)
    orbit = command_int(M.MAV_CMD_DO_ORBIT, M.MAV_FRAME_GLOBAL, 8.0, 1.0, 0.0, math.nan,
                        round(lat * DEG_E7), round(lon * DEG_E7), math.nan)
    assert the_ack(send(vehicle, orbit, clock.now_us)).result == M.MAV_RESULT_DENIED
    assert any(t.startswith("Orbit denied: the 8 m circle is 3.0 m beyond GF_MAX_HOR_DIST") for t in texts(vehicle))
