"""The failsafe matrix (pure): every cause x every value of its parameter gives PX4's action, and the arbiter
flies the most severe one, announces each cause once and clears it once (hand-made inputs, simulated time)."""

import pytest

from autopilot.commander.failsafe_arbiter import Action, Cause, Clear, FailsafeArbiter, Request
from autopilot.commander.failsafe_causes import FailsafeCauses, FailsafeInputs
from autopilot.health_inputs import HEALTHY, HealthInputs
from autopilot.params import ParamError, ParamStore
from sim.mavlink import FlightMode
from sim.mavlink import MavBatteryChargeState as Bat

pytestmark = pytest.mark.unit

S = 1_000_000


def causes_for(params=None, health=HEALTHY, link_lost=False, offboard_lost=False, breach=None, armed_us=0,
               now_us=60 * S, user_landing=False, user_mode=None):
    store = ParamStore.default()
    for name, value in (params or {}).items():
        store.set(name, value)
    causes = FailsafeCauses(store)
    causes.armed(HEALTHY, armed_us)
    return causes.now(FailsafeInputs(health, user_landing, link_lost, offboard_lost, breach, user_mode), now_us)


@pytest.mark.parametrize(("value", "action"), [(0, None), (1, Action.HOLD), (2, Action.RTL), (3, Action.LAND),
                                               (4, None), (5, Action.TERMINATE), (6, Action.DISARM)])
def test_nav_dll_act(value, action):
    request = causes_for({"NAV_DLL_ACT": value}, link_lost=True).get(Cause.DATA_LINK)
    assert (request.action if request else None) is action


_DLL_EXCEPT_MODES = {1: FlightMode.MISSION, 2: FlightMode.LOITER, 4: FlightMode.OFFBOARD}


@pytest.mark.parametrize("mode", [FlightMode.MISSION, FlightMode.LOITER, FlightMode.OFFBOARD, FlightMode.RTL,
                                  FlightMode.TAKEOFF, FlightMode.ORBIT, None])
@pytest.mark.parametrize("mask", range(8))
def test_com_dll_except_ignores_the_link_only_in_the_modes_of_its_bits(mask, mode):
    """PX4 v1.14: bit 0 Mission, bit 1 Hold (AUTO.LOITER), bit 2 Offboard; every other mode still fails safe."""
    params = {"NAV_DLL_ACT": 2, "COM_DLL_EXCEPT": mask}
    request = causes_for(params, link_lost=True, user_mode=mode).get(Cause.DATA_LINK)
    excepted = any(mask & bit and mode is excepted_mode for bit, excepted_mode in _DLL_EXCEPT_MODES.items())
    assert (request is None) is excepted
    assert excepted or request.action is Action.RTL


@pytest.mark.parametrize("bad", [-1, 8, 255])
def test_com_dll_except_out_of_range_is_refused_and_keeps_its_value(bad):
    store = ParamStore.default()
    store.set("COM_DLL_EXCEPT", 5)
    with pytest.raises(ParamError):
        store.set("COM_DLL_EXCEPT", bad)
    assert store.get("COM_DLL_EXCEPT") == 5 and ParamStore.default().get("COM_DLL_EXCEPT") == 0


def test_the_data_link_is_ignored_in_a_users_land():
    assert causes_for({"NAV_DLL_ACT": 2}, link_lost=True, user_landing=True) == {}


@pytest.mark.parametrize(("value", "action"), [(0, Action.HOLD), (1, Action.HOLD), (2, Action.HOLD), (3, Action.RTL),
                                               (4, Action.LAND), (5, Action.HOLD), (6, Action.TERMINATE),
                                               (7, Action.DISARM)])
def test_com_obl_rc_act(value, action):
    assert causes_for({"COM_OBL_RC_ACT": value}, offboard_lost=True)[Cause.OFFBOARD].action is action


@pytest.mark.parametrize(("setting", "level", "action"), [
    (0, Bat.LOW, Action.WARN), (0, Bat.CRITICAL, Action.WARN), (0, Bat.EMERGENCY, Action.WARN),
    (1, Bat.LOW, Action.WARN), (1, Bat.CRITICAL, Action.RTL), (1, Bat.EMERGENCY, Action.RTL),
    (2, Bat.LOW, Action.WARN), (2, Bat.CRITICAL, Action.LAND), (2, Bat.EMERGENCY, Action.LAND),
    (3, Bat.LOW, Action.WARN), (3, Bat.CRITICAL, Action.RTL), (3, Bat.EMERGENCY, Action.LAND),
])
def test_com_low_bat_act(setting, level, action):
    request = causes_for({"COM_LOW_BAT_ACT": setting}, HealthInputs(battery_warning=level))[Cause.BATTERY]
    assert request.action is action
    assert request.text.startswith(("Low battery", "Critical battery", "Emergency battery"))


def test_a_battery_already_low_at_arming_acts_only_when_it_gets_worse():
    store = ParamStore.default()
    store.set("COM_LOW_BAT_ACT", 2)
    causes = FailsafeCauses(store)
    critical = HealthInputs(battery_warning=Bat.CRITICAL)
    causes.armed(critical, 0)
    assert causes.now(FailsafeInputs(critical, False, False, False, None), S)[Cause.BATTERY].action is Action.WARN
    emergency = FailsafeInputs(HealthInputs(battery_warning=Bat.EMERGENCY), False, False, False, None)
    assert causes.now(emergency, S)[Cause.BATTERY].action is Action.LAND


@pytest.mark.parametrize(("value", "action"), [(0, Action.NONE), (1, Action.WARN), (2, Action.HOLD), (3, Action.RTL),
                                               (4, Action.TERMINATE), (5, Action.LAND)])
def test_gf_action(value, action):
    assert causes_for({"GF_ACTION": value}, breach="Geofence breached: x")[Cause.GEOFENCE].action is action


@pytest.mark.parametrize(("vertical", "fs_act", "action"), [(True, 0, Action.DESCEND), (True, 1, Action.TERMINATE),
                                                            (False, 0, Action.TERMINATE)])
def test_position_loss_descends_while_the_height_is_known(vertical, fs_act, action):
    health = HealthInputs(horizontal_position_valid=False, vertical_position_valid=vertical)
    assert causes_for({"COM_POS_FS_ACT": fs_act}, health)[Cause.POSITION].action is action


@pytest.mark.parametrize(("since_arming_s", "breaker", "action"), [
    (2.0, 121212, Action.DISARM),  # within COM_SPOOLUP_TIME + 3 s: lockdown
    (10.0, 121212, Action.WARN),  # PX4's default: termination disabled, only a warning
    (10.0, 0, Action.TERMINATE),
])
def test_attitude_failure(since_arming_s, breaker, action):
    request = causes_for({"CBRK_FLIGHTTERM": breaker}, HealthInputs(attitude_failure=True), armed_us=0,
                         now_us=int(since_arming_s * S))[Cause.ATTITUDE]
    assert request.action is action


def test_healthy_means_no_cause():
    assert causes_for({"NAV_DLL_ACT": 2}) == {}


# ----- the arbiter ----------------------------------------------------------------------------------------

LAND = Request(Action.LAND, "Emergency battery level! Land now")
RTL = Request(Action.RTL, "data link lost")


def texts(arbiter):
    return [event.text for event in arbiter.drain_events()]


def test_the_most_severe_action_wins_and_a_weaker_one_never_replaces_it():
    arbiter = FailsafeArbiter()
    assert arbiter.update({Cause.BATTERY: LAND}, 0, 0.0) is Action.LAND
    assert arbiter.update({Cause.BATTERY: LAND, Cause.DATA_LINK: RTL}, S, 0.0) is Action.LAND
    assert texts(arbiter) == ["Failsafe activated: Emergency battery level! Land now (Land)",
                              "Failsafe activated: data link lost (Land continues)"]
    assert arbiter.update({Cause.DATA_LINK: RTL}, 2 * S, 0.0) is Action.LAND  # land ends on a mode change only


def test_a_stronger_action_replaces_a_weaker_one():
    arbiter = FailsafeArbiter()
    assert arbiter.update({Cause.DATA_LINK: RTL}, 0, 0.0) is Action.RTL
    assert arbiter.update({Cause.DATA_LINK: RTL, Cause.BATTERY: LAND}, S, 0.0) is Action.LAND


def test_each_cause_triggers_once_and_clears_once():
    arbiter = FailsafeArbiter()
    for k in range(50):
        arbiter.update({Cause.DATA_LINK: RTL}, k * 20_000, 0.0)
    for k in range(50, 100):
        arbiter.update({}, k * 20_000, 0.0)
    assert texts(arbiter) == ["Failsafe activated: data link lost (Return)", "Data link regained"]
    assert arbiter.selected is Action.RTL  # a return goes on after the link is back, until a mode change


def test_the_hold_delay_holds_for_com_fail_act_t_then_returns():
    arbiter = FailsafeArbiter()
    flown = {k * 20_000: arbiter.update({Cause.DATA_LINK: RTL}, k * 20_000, 5.0) for k in range(300)}
    assert texts(arbiter) == ["Failsafe activated: data link lost (Hold, then Return in 5 s)"]
    assert {t for t, action in flown.items() if action is Action.HOLD} == {k * 20_000 for k in range(250)}
    assert flown[5 * S] is Action.RTL


def test_no_hold_delay_for_a_hold_a_disarm_or_a_termination():
    arbiter = FailsafeArbiter()
    assert arbiter.update({Cause.ATTITUDE: Request(Action.TERMINATE, "x", Clear.NEVER)}, 0, 5.0) is Action.TERMINATE


def test_a_mode_change_ends_a_return_but_not_a_descend_or_a_termination():
    arbiter = FailsafeArbiter()
    descend = Request(Action.DESCEND, "position estimate lost", Clear.WHEN_CONDITION_CLEARS)
    arbiter.update({Cause.DATA_LINK: RTL, Cause.POSITION: descend}, 0, 0.0)
    assert arbiter.blocking() == descend
    arbiter.took_over()
    assert arbiter.selected is Action.DESCEND
    arbiter.update({Cause.DATA_LINK: RTL}, S, 0.0)  # the position is back: the descend ends with it
    assert arbiter.selected is Action.NONE and arbiter.blocking() is None


def test_a_worse_battery_level_triggers_again():
    arbiter = FailsafeArbiter()
    arbiter.update({Cause.BATTERY: Request(Action.WARN, "Low battery level! Return advised",
                                           Clear.WHEN_CONDITION_CLEARS)}, 0, 0.0)
    assert arbiter.update({Cause.BATTERY: Request(Action.RTL, "Critical battery level! Return now")}, S, 0.0) \
        is Action.RTL
    assert texts(arbiter) == ["Low battery level! Return advised",
                              "Failsafe activated: Critical battery level! Return now (Return)"]
