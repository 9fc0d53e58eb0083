"""Failsafes on the in-process vehicle (real commander, navigator, control and physics; fake clock): what each
does and when, on simulated time, driven by hand-made HealthInputs and GCS heartbeats."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.health_inputs import HealthInputs
from sim.mavlink import FlightMode, MavBatteryChargeState, MavSeverity
from tests.autopilot_process import in_process_vehicle, over_the_wire, pin_health
from tests.protocol.test_commander import Clock, arm_and_take_off, fly, texts

pytestmark = pytest.mark.protocol

M = mavlink
GCS_SYSID = 255


def heartbeat(sysid=GCS_SYSID):
    return over_the_wire(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3), sysid, 190)


def flying(**params):
    vehicle, clock = in_process_vehicle(), Clock()
    for name, value in params.items():
        vehicle.store.set(name, value)
    vehicle.handle(0, heartbeat(), clock.now_us)  # a link-loss failsafe needs a link to arm
    arm_and_take_off(vehicle, clock)
    texts(vehicle)
    return vehicle, clock


def fly_with_heartbeats(vehicle, clock, seconds, sysid=GCS_SYSID, period_s=1.0, until=None):
    """Heartbeats from `sysid` every period_s while flying; True once until(vehicle) holds."""
    for _ in range(int(seconds / period_s)):
        vehicle.handle(0, heartbeat(sysid), clock.now_us)
        if fly(vehicle, clock, period_s, until=until) and until is not None:
            return True
    return until is None


def mode_is(mode):
    return lambda v: v.commander.mode is mode


@pytest.mark.parametrize(("action", "mode"), [(1, FlightMode.LOITER), (2, FlightMode.RTL), (3, FlightMode.LAND)])
def test_link_loss_acts_at_com_dl_loss_t_and_restoring_clears_it_once(action, mode):
    vehicle, clock = flying(NAV_DLL_ACT=action, COM_DL_LOSS_T=5.0, COM_FAIL_ACT_T=0.0)
    vehicle.handle(0, heartbeat(), clock.now_us)
    last_heartbeat_us = clock.now_us
    if mode is FlightMode.LOITER:  # already holding: the proof is the failsafe flag and its text
        assert fly(vehicle, clock, 6.0, until=lambda v: v.commander.failsafe)
    else:
        assert fly(vehicle, clock, 6.0, until=mode_is(mode))
    assert (clock.now_us - last_heartbeat_us) * 1e-6 == pytest.approx(5.0, abs=0.05)
    label = {1: "Hold", 2: "Return", 3: "Land"}[action]
    events = texts(vehicle)
    assert events[0] == f"Failsafe activated: data link lost ({label})"
    assert (f"Mode {mode.name}" in events) is (mode is not FlightMode.LOITER)
    fly_with_heartbeats(vehicle, clock, 3.0)
    assert texts(vehicle).count("Data link regained") == 1


def test_an_intermittent_link_shorter_than_the_timeout_never_triggers():
    vehicle, clock = flying(NAV_DLL_ACT=2, COM_DL_LOSS_T=5.0)
    for _ in range(12):  # 2 s of heartbeats, then 3 s of silence, for 60 s
        fly_with_heartbeats(vehicle, clock, 2.0)
        fly(vehicle, clock, 3.0)
    assert not vehicle.commander.failsafe and vehicle.commander.mode is FlightMode.LOITER
    assert not [t for t in texts(vehicle) if "Failsafe" in t or "Data link" in t]


def test_heartbeats_from_another_system_do_not_feed_the_link_timer():
    vehicle, clock = flying(NAV_DLL_ACT=1, COM_DL_LOSS_T=5.0)  # MAV_GCS_SYSID 0: the first GCS heard is it
    fly_with_heartbeats(vehicle, clock, 2.0)
    assert fly_with_heartbeats(vehicle, clock, 8.0, sysid=77, until=lambda v: v.commander.failsafe)
    assert "Failsafe activated: data link lost (Hold)" in texts(vehicle)


def test_a_link_loss_return_that_begins_at_home_reports_rtl_until_it_disarms():
    vehicle, clock = flying(NAV_DLL_ACT=2, COM_DL_LOSS_T=5.0, COM_FAIL_ACT_T=0.0)
    vehicle.handle(0, heartbeat(), clock.now_us)
    modes = set()

    def disarmed(v):
        modes.add(v.commander.mode)
        return not v.commander.armed

    assert fly(vehicle, clock, 40.0, until=disarmed)
    assert FlightMode.RTL in modes and FlightMode.LAND not in modes


def test_the_hold_delay_holds_com_fail_act_t_before_the_return():
    vehicle, clock = flying(NAV_DLL_ACT=2, COM_DL_LOSS_T=5.0)  # COM_FAIL_ACT_T 5 s, PX4's default
    vehicle.handle(0, heartbeat(), clock.now_us)
    start_us = clock.now_us
    assert fly(vehicle, clock, 12.0, until=mode_is(FlightMode.RTL))
    assert (clock.now_us - start_us) * 1e-6 == pytest.approx(10.0, abs=0.05)
    assert "Failsafe activated: data link lost (Hold, then Return in 5 s)" in texts(vehicle)


def test_an_emergency_land_is_not_turned_into_a_return_by_a_link_loss():
    vehicle, clock = flying(NAV_DLL_ACT=2, COM_DL_LOSS_T=5.0, COM_LOW_BAT_ACT=3, COM_FAIL_ACT_T=0.0)
    vehicle.handle(0, heartbeat(), clock.now_us)
    pin_health(vehicle, HealthInputs(battery_warning=MavBatteryChargeState.EMERGENCY, battery_remaining_frac=0.04))
    fly(vehicle, clock, 0.1)
    assert vehicle.commander.mode is FlightMode.LAND
    fly(vehicle, clock, 6.0)
    assert vehicle.commander.mode is FlightMode.LAND
    assert "Failsafe activated: data link lost (Land continues)" in texts(vehicle)


@pytest.mark.parametrize(("setting", "level", "mode"), [(0, MavBatteryChargeState.CRITICAL, FlightMode.LOITER),
                                                        (3, MavBatteryChargeState.CRITICAL, FlightMode.RTL),
                                                        (2, MavBatteryChargeState.CRITICAL, FlightMode.LAND)])
def test_battery_warnings_warn_return_or_land(setting, level, mode):
    vehicle, clock = flying(COM_LOW_BAT_ACT=setting, COM_FAIL_ACT_T=0.0)
    pin_health(vehicle, HealthInputs(battery_warning=MavBatteryChargeState.LOW, battery_remaining_frac=0.14))
    fly(vehicle, clock, 0.1)
    assert vehicle.commander.mode is FlightMode.LOITER  # low only warns
    pin_health(vehicle, HealthInputs(battery_warning=level, battery_remaining_frac=0.06))
    fly(vehicle, clock, 0.1)
    assert vehicle.commander.mode is mode
    events = [e for e in vehicle.drain_events()]
    assert any(e.text == "Low battery level! Return advised" and e.severity == MavSeverity.WARNING for e in events)
    assert any("Critical battery level! Return now" in e.text for e in events)


def test_position_loss_descends_in_land_and_refuses_other_modes():
    vehicle, clock = flying()
    start = vehicle.sim.state.pos_ned_m
    pin_health(vehicle, HealthInputs(horizontal_position_valid=False))
    fly(vehicle, clock, 0.1)
    assert vehicle.commander.mode is FlightMode.LAND  # PX4 reports Descend as AUTO.LAND
    assert not vehicle.commander.set_mode(FlightMode.LOITER, vehicle.state, False, clock.now_us).accepted
    assert fly(vehicle, clock, 15.0, until=lambda v: v.landed)
    assert math.dist(vehicle.sim.state.pos_ned_m[:2], start[:2]) < 0.5
    assert "Failsafe activated: position estimate lost (Descend)" in texts(vehicle)


def test_an_attitude_failure_on_the_ground_after_arming_disarms():
    vehicle, clock = in_process_vehicle(), Clock()
    assert vehicle.commander.arm(vehicle.landed, clock.now_us).accepted
    pin_health(vehicle, HealthInputs(attitude_failure=True))
    fly(vehicle, clock, 0.1)
    assert not vehicle.commander.armed and "Disarmed by failsafe" in texts(vehicle)


def test_an_attitude_failure_with_the_default_breaker_only_warns():
    vehicle, clock = flying()
    fly(vehicle, clock, 2.0)  # past COM_SPOOLUP_TIME + 3 s after arming
    pin_health(vehicle, HealthInputs(attitude_failure=True))
    fly(vehicle, clock, 0.1)
    assert vehicle.commander.armed and vehicle.commander.mode is FlightMode.LOITER
    assert "Attitude failure (FD_FAIL_R / FD_FAIL_P exceeded): termination disabled by CBRK_FLIGHTTERM" \
        in texts(vehicle)


def test_an_attitude_failure_terminates_with_the_breaker_off_and_arming_stays_refused():
    vehicle, clock = flying(CBRK_FLIGHTTERM=0)
    fly(vehicle, clock, 2.0)
    pin_health(vehicle, HealthInputs(attitude_failure=True))
    fly(vehicle, clock, 0.1)
    assert not vehicle.commander.armed
    assert "Disarmed by flight termination" in texts(vehicle)
    assert vehicle.commander._arming.prearm_failure(True, FlightMode.LOITER, None) == \
        "flight terminated: restart the autopilot"
    pin_health(vehicle, HealthInputs())
    assert fly(vehicle, clock, 10.0, until=lambda v: v.landed)  # it falls (and crashes: motors off from 2.5 m)
    assert vehicle.commander.arm(True, clock.now_us).reason.endswith("restart the autopilot")


def test_a_mission_without_a_takeoff_item_takes_off_to_mis_takeoff_alt_first():
    from tests.protocol.test_mission_vehicle import Wired, local

    w = Wired()
    w.vehicle.commander.mission_takes_off = w.vehicle._mission.takes_off  # as main.py wires it
    w.upload([local(0, M.MAV_CMD_NAV_WAYPOINT, n=3.0, d=-4.0), local(1, M.MAV_CMD_NAV_WAYPOINT, n=3.0, e=3.0, d=-4.0)])
    assert w.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == M.MAV_RESULT_ACCEPTED
    assert w.command(M.MAV_CMD_MISSION_START, 0.0, 0.0) == M.MAV_RESULT_ACCEPTED
    commander = w.vehicle.commander
    assert commander.mode is FlightMode.MISSION  # PX4's mission flies the climb itself: MISSION throughout
    home_down_m = commander.home.pos_ned_m[2]
    climbed = []
    while commander._mission_after_takeoff and w.now_us < 20_000_000:
        w.run(0.1)
        assert commander.mode is FlightMode.MISSION
        climbed.append((home_down_m - w.vehicle.state.pos_ned_m[2], math.hypot(*w.vehicle.state.pos_ned_m[:2])))
    assert climbed[-1][0] == pytest.approx(w.vehicle.store.get("MIS_TAKEOFF_ALT"), abs=0.2)
    assert max(offset for _, offset in climbed) < 0.3  # straight up, not along the first leg from the ground
    w.run(20.0)
    assert {m.seq for m in w.sent if m.get_type() == "MISSION_ITEM_REACHED"} == {0, 1}
    assert any(m.get_type() == "STATUSTEXT" and m.text.startswith("Mission has no takeoff item") for m in w.sent)


def test_do_set_home_moves_the_reference_of_relative_altitudes():
    from autopilot.mission.geometry import MissionFrames

    vehicle = in_process_vehicle()
    frames = MissionFrames(vehicle.origin, vehicle.origin.ref_alt_m - vehicle.commander.home.pos_ned_m[2])
    vehicle.home_listeners.append(lambda home: frames.move_home(vehicle.origin.ref_alt_m - home.pos_ned_m[2]))
    before = frames.down_m(M.MAV_FRAME_GLOBAL_RELATIVE_ALT, 10.0)
    lat, lon, alt = vehicle.origin.to_global(0.0, 0.0, vehicle.commander.home.pos_ned_m[2] - 5.0)
    from tests.protocol.test_commands import command_long, send, the_ack

    assert the_ack(send(vehicle, command_long(M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, lat, lon, alt))).result == 0
    assert frames.down_m(M.MAV_FRAME_GLOBAL_RELATIVE_ALT, 10.0) == pytest.approx(before - 5.0, abs=1e-6)
