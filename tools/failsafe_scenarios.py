"""Scenarios 9-15 of reliability.md section 7 against one real autopilot process (PX4's open field), timed on
simulated time: each is `scenario(probe, seed) -> {figure: value}` and raises AssertionError naming what failed.

    run_scenario("gcs_loss", seed=3, speedup=10.0, instance=161) -> {"worst_timing_error_s": 0.12, ...}

9 prearm: arming refused (non-ACCEPTED within 1 s, a CRITICAL "Preflight Fail: ...") for a fence away from the
  vehicle, a battery below COM_ARM_BAT_MIN and no GPS; MISSION without a mission refused; still disarmed 10 s on.
10 gcs_loss: NAV_DLL_ACT off / Hold / Return / Land with COM_DL_LOSS_T 5 s and a spoofer's GCS heartbeats: each
  acts 5.0 +- 0.5 s after the last GCS heartbeat, the link's return is said and the mode can be changed; off
  leaves the mode for 10 s.
11 intermittent: 2 s on / 3 s off for INTERMITTENT_S: no failsafe; then a 7 s gap: one Land, no flapping; the
  link back, a takeover, another gap: the same action again.
12 offboard: OFFBOARD refused without a stream; a position 5 m away reached within 0.3 m in 10 s; the stream
  stopped: the failsafe within COM_OF_LOSS_T + 0.2 s, holding; the return lands within 2 m of home.
13 geofence: a polygon of two vertices refused; GF_MAX_HOR_DIST 50 m set while flying 80 m out at 5 m/s: the
  breach within 1 s of the crossing (before it, with GF_PREDICT), overshoot under 5 m, GF_ACTION flown.
14 battery: COM_LOW_BAT_ACT 3: low warns (BATTERY_STATUS LOW, no mode change), critical returns, emergency lands,
  and a link loss during that landing does not cancel it.
15 accuracy: a square mission of 20 m legs at 10 m: cross-track under 5 m, done within 60 s, the return ends
  within 10 m of home and disarms.
"""

import math
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import FlightMode, MavCmd, MavFrame, MavMissionType
from tests.autopilot_process import running_autopilot
from tools.failsafe_probe import GCS, SPOOFER, Probe

M = mavlink
INTERMITTENT_S = 60.0
DL_LOSS_S = 5.0
POSITION_ONLY = 8 | 16 | 32 | 64 | 128 | 256 | 1024 | 2048
"""SET_POSITION_TARGET_LOCAL_NED type_mask: ignore velocity, acceleration, yaw and yaw rate."""
RELATIVE = MavFrame.GLOBAL_RELATIVE_ALT_INT


def refused(result: int | None) -> bool:
    return result is not None and result != M.MAV_RESULT_ACCEPTED


def arm_refusal(p: Probe, reason: str) -> float:
    """ARM refused, with a "Preflight Fail: <reason>" STATUSTEXT within 1 s; the simulated seconds to it."""
    sent_ms = p.time_ms
    assert refused(p.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)), f"armed despite {reason}"
    return (p.wait_said(1.0, "Preflight Fail: " + reason, sent_ms) - sent_ms) / 1e3


def prearm(p: Probe, seed: int) -> dict:
    p.set_param("SYS_FAILURE_EN", 1)
    began_ms, delays = p.time_ms, []
    assert refused(p.set_mode(FlightMode.MISSION)), "MISSION accepted without a mission"
    p.wait_said(1.0, "MISSION denied", began_ms)
    corner = 30.0 + seed % 5
    square = [(corner, corner), (corner + 10, corner), (corner + 10, corner + 10), (corner, corner + 10)]
    fence = [(MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, MavFrame.GLOBAL, 4.0, n, e, 0.0, 0.0) for n, e in square]
    assert p.upload(MavMissionType.FENCE, fence) == M.MAV_MISSION_ACCEPTED
    delays.append(arm_refusal(p, "Vehicle outside geofence"))
    assert p.upload(MavMissionType.FENCE, []) == M.MAV_MISSION_ACCEPTED
    assert p.command(M.MAV_CMD_INJECT_FAILURE, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF) == 0
    p.wait(3.0, lambda: not p.prearm_ok(), "the failed GPS seen")
    delays.append(arm_refusal(p, ""))
    assert p.command(M.MAV_CMD_INJECT_FAILURE, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OK) == 0
    p.wait(15.0, p.prearm_ok, "ready to arm again with GPS back")
    p.set_param("COM_ARM_BAT_MIN", 0.5, integer=False)
    assert p.command(M.MAV_CMD_INJECT_FAILURE, M.FAILURE_UNIT_SYSTEM_BATTERY, M.FAILURE_TYPE_WRONG) == 0
    p.wait(3.0, lambda: not p.prearm_ok(), "the low battery seen")
    delays.append(arm_refusal(p, "Battery"))
    p.wait(10.0)
    assert not any(armed for t, _, armed in p.modes if t >= began_ms), "armed during the refusals"
    return {"refusals": len(delays) + 1, "worst_refusal_s": round(max(delays), 3)}


def gcs_loss(p: Probe, seed: int) -> dict:
    errors = []
    for action, mode, label in ((0, None, ""), (1, FlightMode.LOITER, "Hold"), (2, FlightMode.RTL, "Return"),
                                (3, FlightMode.LAND, "Land")):
        p.heartbeat_from = GCS
        p.set_param("NAV_DLL_ACT", action)
        p.set_param("COM_DL_LOSS_T", DL_LOSS_S, integer=False)
        p.set_param("COM_FAIL_ACT_T", 0.0, integer=False)
        p.take_off()
        p.heartbeat_from = SPOOFER  # GCS heartbeats from another system must not hold the failsafe off
        silent_ms = p.last_gcs_heartbeat_ms
        if mode is None:
            p.wait(2 * DL_LOSS_S)
            assert p.said("Failsafe activated", silent_ms) is None and p.mode() is FlightMode.LOITER, "acted while off"
        else:
            said_ms = p.wait_said(DL_LOSS_S + 3.0, f"Failsafe activated: data link lost ({label})", silent_ms)
            after_s = (said_ms - silent_ms) / 1e3
            assert abs(after_s - DL_LOSS_S) <= 0.5, f"{label} after {after_s:.2f} s, not {DL_LOSS_S} +- 0.5"
            errors.append(abs(after_s - DL_LOSS_S))
            p.wait_mode(3.0, mode)
            p.heartbeat_from = GCS
            p.wait_said(3.0, "Data link regained", silent_ms)
            if p.armed():
                assert p.set_mode(FlightMode.LOITER) == M.MAV_RESULT_ACCEPTED, "no mode change after the link's return"
        p.heartbeat_from = GCS
        p.land_and_disarm()
    return {"worst_timing_error_s": round(max(errors), 3)}


def intermittent(p: Probe, seed: int) -> dict:
    p.set_param("NAV_DLL_ACT", 3)
    p.set_param("COM_DL_LOSS_T", DL_LOSS_S, integer=False)
    p.set_param("COM_FAIL_ACT_T", 0.0, integer=False)
    p.take_off(5.0)
    began_ms = p.time_ms
    while p.time_ms < began_ms + INTERMITTENT_S * 1000:
        p.heartbeat_from = GCS
        p.wait(2.0)
        p.heartbeat_from = None
        p.wait(3.0)
    p.heartbeat_from = GCS
    p.wait(0.5)
    during = p.count("Failsafe activated", began_ms)
    assert during == 0 and p.mode() is FlightMode.LOITER, f"{during} failsafes from gaps shorter than the timeout"
    actions = []
    for _ in range(2):
        gap_ms = p.time_ms
        p.heartbeat_from = None
        p.wait(DL_LOSS_S + 2.0)
        triggered = [text for t, text in p.texts if t >= gap_ms and text.startswith("Failsafe activated")]
        assert len(triggered) == 1, f"{len(triggered)} failsafes for one gap"
        flown = {mode for t, mode, armed in p.modes if t > (p.said("Failsafe activated", gap_ms) or 0) + 1000}
        assert flown == {FlightMode.LAND}, f"modes after the trigger: {flown}"
        actions.append(triggered[0])
        p.heartbeat_from = GCS
        p.wait_said(3.0, "Data link regained", gap_ms)
        assert p.set_mode(FlightMode.LOITER) == M.MAV_RESULT_ACCEPTED, "no takeover after the link's return"
    assert actions[0] == actions[1], f"the second action differs: {actions}"
    p.land_and_disarm()
    return {"failsafes_from_short_gaps": during}


def offboard(p: Probe, seed: int) -> dict:
    assert refused(p.set_mode(FlightMode.OFFBOARD)), "OFFBOARD accepted without setpoints"
    p.take_off(3.0)
    n, e, d = p.pos_ned_m or (0.0, 0.0, 0.0)
    target = (n + 5.0, e + (seed % 3) - 1.0, d)
    p.setpoint = lambda mav: mav.set_position_target_local_ned_send(
        p.time_ms, p.sysid, 1, M.MAV_FRAME_LOCAL_NED, POSITION_ONLY, *target, 0, 0, 0, 0, 0, 0, 0, 0)
    p.wait(1.0)
    assert p.set_mode(FlightMode.OFFBOARD) == M.MAV_RESULT_ACCEPTED, "OFFBOARD refused with a stream"
    started_ms = p.time_ms
    p.wait(10.0, lambda: math.dist(p.pos_ned_m or (0, 0, 0), target) < 0.3, "the offboard target within 0.3 m")
    reached_s = (p.time_ms - started_ms) / 1e3
    p.setpoint = None
    stopped_ms = p.last_setpoint_ms
    loss_s = (p.wait_said(3.0, "Failsafe activated: offboard setpoints lost", stopped_ms) - stopped_ms) / 1e3
    loss_limit_s = p.params.get("COM_OF_LOSS_T", 1.0) + 0.2 + 0.1  # and one telemetry sample of resolution
    assert loss_s <= loss_limit_s, f"offboard loss acted after {loss_s:.2f} s"
    p.wait(3.0, lambda: p.mode() is FlightMode.LOITER, "holding after the offboard loss")
    assert p.set_mode(FlightMode.RTL) == M.MAV_RESULT_ACCEPTED
    p.wait(40.0, lambda: not p.armed(), "disarmed after the return")
    north, east, _ = p.from_home_m()
    assert math.hypot(north, east) < 2.0, f"landed {math.hypot(north, east):.2f} m from home"
    return {"offboard_loss_s": round(loss_s, 3), "target_reached_s": round(reached_s, 2)}


def geofence(p: Probe, seed: int) -> dict:
    action, mode, label = ((2, FlightMode.LOITER, "Hold"), (3, FlightMode.RTL, "Return"),
                           (5, FlightMode.LAND, "Land"))[seed % 3]
    two = [(MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, MavFrame.GLOBAL, 2.0, n, 0.0, 0.0, 0.0) for n in (0.0, 9.0)]
    assert p.upload(MavMissionType.FENCE, two) == M.MAV_MISSION_ERROR, "a two-vertex polygon accepted"
    p.set_param("GF_ACTION", action)
    p.set_param("COM_FAIL_ACT_T", 0.0, integer=False)
    p.set_param("GF_MAX_VER_DIST", 30.0, integer=False)
    p.take_off(5.0)
    lat, lon = p.global_point(80.0, 0.0)
    assert p.command(M.MAV_CMD_DO_REPOSITION, 5.0, 1, 0, math.nan, lat, lon, math.nan) == M.MAV_RESULT_ACCEPTED
    p.set_param("GF_MAX_HOR_DIST", 50.0, integer=False)
    went = {"north_m": 0.0, "crossed_ms": None}

    def breached() -> bool:
        north = p.from_home_m()[0]
        went["north_m"] = max(went["north_m"], north)
        if north > 50.0 and went["crossed_ms"] is None:
            went["crossed_ms"] = p.time_ms
        return p.said("Failsafe activated: Geofence breached") is not None

    p.wait(40.0, breached, "the geofence breach")
    said_ms = p.said("Failsafe activated: Geofence breached") or 0
    said = [text for _, text in p.texts if text.startswith("Failsafe activated: Geofence")]
    assert said and said[0].endswith(f"({label})"), f"the breach said {said}, not ({label})"
    if went["crossed_ms"] is not None:
        assert said_ms - went["crossed_ms"] <= 1000, "the breach caught over 1 s after the crossing"
    p.wait(5.0, lambda: breached() and p.mode() is mode, f"{mode.name} after the breach")
    p.wait(3.0, breached)
    overshoot = went["north_m"] - 50.0
    assert overshoot < 5.0, f"{overshoot:.2f} m beyond the fence"
    return {"overshoot_m": round(overshoot, 2), "action": label}


def battery(p: Probe, seed: int) -> dict:
    for name, value, integer in (("COM_LOW_BAT_ACT", 3, True), ("BAT_LOW_THR", 0.5, False),
                                 ("BAT_CRIT_THR", 0.15, False), ("BAT_EMERGEN_THR", 0.1, False),
                                 ("NAV_DLL_ACT", 2, True), ("COM_DL_LOSS_T", DL_LOSS_S, False),
                                 ("COM_FAIL_ACT_T", 0.0, False)):
        p.set_param(name, value, integer)
    p.take_off(10.0)
    p.set_param("SIM_BAT_DRAIN", 40.0, integer=False)
    p.wait_said(60.0, "Low battery level")
    p.wait(5.0, lambda: p.charge_state == M.MAV_BATTERY_CHARGE_STATE_LOW, "BATTERY_STATUS LOW")
    assert p.mode() is FlightMode.LOITER, "a mode change at the low warning"
    p.wait_said(30.0, "Failsafe activated: Critical battery")
    p.heartbeat_from = None  # the link goes too: its timeout ends during the emergency landing
    p.wait_mode(3.0, FlightMode.RTL)
    emergency_ms = p.wait_said(10.0, "Failsafe activated: Emergency battery")
    p.wait_mode(3.0, FlightMode.LAND)
    p.wait_said(DL_LOSS_S + 3.0, "Failsafe activated: data link lost")
    assert p.said("Failsafe activated: data link lost (Land continues)") is not None, "the link loss took over"
    p.wait(30.0, lambda: not p.armed(), "disarmed after the emergency landing")
    flown = {mode for t, mode, armed in p.modes if t > emergency_ms + 1000 and armed}
    assert flown <= {FlightMode.LAND}, f"modes after the emergency: {flown}"
    return {"land_continued": True}


def accuracy(p: Probe, seed: int) -> dict:
    corners = [(20.0, 0.0), (20.0, 20.0), (0.0, 20.0), (0.0, 0.0)]
    items = [(MavCmd.NAV_TAKEOFF, RELATIVE, 0.0, 0.0, 0.0, 10.0, 0.0)]
    items += [(MavCmd.NAV_WAYPOINT, RELATIVE, 0.0, n, e, 10.0, 0.5) for n, e in corners]
    items += [(MavCmd.NAV_RETURN_TO_LAUNCH, MavFrame.MISSION, 0.0, 0.0, 0.0, 0.0, 0.0)]
    assert p.upload(MavMissionType.MISSION, items) == M.MAV_MISSION_ACCEPTED
    p.wait(30.0, p.prearm_ok, "ready to arm")
    assert p.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    started_ms = p.time_ms
    assert p.set_mode(FlightMode.MISSION) == M.MAV_RESULT_ACCEPTED
    worst = {"m": 0.0}
    legs = list(zip([(0.0, 0.0), *corners[:-1]], corners, strict=True))

    def track() -> Callable[[], bool]:
        def flown_to(seq: int) -> bool:
            north, east, height = p.from_home_m()
            if any(s >= 1 for _, s in p.reached) and height > 8.0:
                worst["m"] = max(worst["m"], min(_to_segment((north, east), a, b) for a, b in legs))
            return any(s >= seq for _, s in p.reached)
        return lambda: flown_to(len(corners))

    p.wait(60.0, track(), "the square flown")
    done_s = (p.time_ms - started_ms) / 1e3
    assert worst["m"] < 5.0, f"cross-track {worst['m']:.2f} m"
    p.wait(60.0, lambda: not p.armed(), "disarmed after the return")
    north, east, height = p.from_home_m()
    ended = f"the return ended at ({north:.1f}, {east:.1f}, {height:.1f}) m from home"
    assert math.hypot(north, east) < 10.0 and height <= 1.0, ended
    return {"cross_track_m": round(worst["m"], 2), "mission_s": round(done_s, 1)}


def _to_segment(point: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    (px, py), (ax, ay), (bx, by) = point, a, b
    length2 = (bx - ax) ** 2 + (by - ay) ** 2
    t = max(0.0, min(1.0, ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / length2)) if length2 else 0.0
    return math.hypot(px - ax - t * (bx - ax), py - ay - t * (by - ay))


SCENARIOS: dict[str, Callable[[Probe, int], dict]] = {
    "prearm": prearm, "gcs_loss": gcs_loss, "intermittent": intermittent, "offboard": offboard,
    "geofence": geofence, "battery": battery, "accuracy": accuracy,
}
"""Scenarios 9-15, in that order."""


def run_scenario(name: str, seed: int, speedup: float, instance: int) -> dict:
    """One scenario on a fresh autopilot (PX4's open field, --seed seed) at the speed-up."""
    with running_autopilot(instance, None, None, speedup=speedup, extra_args=["--seed", str(seed)]) as ap:
        probe = Probe(ap)
        probe.ready()
        return SCENARIOS[name](probe, seed)
