"""Failure injection through the real autopilot process over UDP (pymavlink on the API link), timed on the
vehicle's simulated clock (time_boot_ms): INJECT_FAILURE refused until SYS_FAILURE_EN, GPS off (no fix, the
estimator's position flags drop after the dead-reckoning limit, FAILURE_TYPE_OK restores them), the MAVLink
signal off, a fast-drained battery (BATTERY_STATUS falling, the LOW warning), a motor off (crash, disarm);
and the same failures at a simulated time from the command line (--fail)."""

import math
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.param_protocol import int_to_wire
from sim.mavlink import FlightMode
from tests.autopilot_process import mavlink_client, running_autopilot

M = mavlink
INSTANCE, CLI_INSTANCE = 120, 121
WARNED = (M.MAV_BATTERY_CHARGE_STATE_LOW, M.MAV_BATTERY_CHARGE_STATE_CRITICAL, M.MAV_BATTERY_CHARGE_STATE_EMERGENCY)
pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE, CLI_INSTANCE)]
SPEEDUP = 20.0
WALL_LIMIT_S = 30.0
LOITER = FlightMode.LOITER.custom_mode
BATTERY_PERIOD_S = 2.5
"""BATTERY_STATUS streams at 0.5 Hz on the API link (PX4's ONBOARD rate): a wait spans one period and a margin."""


class Watch:
    """The vehicle's messages as they come: its simulated time (newest time_boot_ms) and STATUSTEXTs with it."""

    def __init__(self, mav, system_id):
        self.mav, self.system_id = mav, system_id
        self.time_ms = 0
        self.texts: list[tuple[int, str]] = []

    def recv(self):
        msg = self.mav.recv_match(blocking=True, timeout=0.5)
        if msg is None or msg.get_srcSystem() != self.system_id:
            return None
        self.time_ms = max(self.time_ms, getattr(msg, "time_boot_ms", 0))
        if msg.get_type() == "STATUSTEXT":
            self.texts.append((self.time_ms, msg.text))
        return msg

    def wait(self, msg_type, accept, sim_timeout_s, what):
        """The first msg_type that `accept` takes, within sim_timeout_s of simulated time."""
        deadline_ms, wall_end = self.time_ms + sim_timeout_s * 1000, time.monotonic() + WALL_LIMIT_S
        while self.time_ms <= deadline_ms and time.monotonic() < wall_end:
            msg = self.recv()
            if msg is not None and msg.get_type() == msg_type and accept(msg):
                return msg
        raise AssertionError(f"{what}: not within {sim_timeout_s} s simulated (now {self.time_ms / 1e3:.1f} s)")

    def said(self, text, sim_timeout_s):
        """When (time_ms) the vehicle said a STATUSTEXT starting with `text`."""
        self.wait("STATUSTEXT", lambda m: m.text.startswith(text), sim_timeout_s, f"STATUSTEXT {text!r}")
        return self.time_ms

    def command(self, command, *params, wall_timeout_s=3.0):
        """COMMAND_LONG; its ACK's result, or None when none came within the wall timeout."""
        p = list(params) + [math.nan] * (7 - len(params))
        self.mav.mav.command_long_send(self.system_id, 1, command, 0, *p)
        end = time.monotonic() + wall_timeout_s
        while time.monotonic() < end:
            msg = self.recv()
            if msg is not None and msg.get_type() == "COMMAND_ACK" and msg.command == command:
                return msg.result
        return None

    def inject(self, unit, kind, instance=0):
        return self.command(M.MAV_CMD_INJECT_FAILURE, unit, kind, instance)

    def set_param(self, name, value, int32=False):
        wire, kind = (int_to_wire(value), M.MAV_PARAM_TYPE_INT32) if int32 else (value, M.MAV_PARAM_TYPE_REAL32)
        self.mav.mav.param_set_send(self.system_id, 1, name.encode(), wire, kind)
        self.wait("PARAM_VALUE", lambda m: m.param_id == name, 5.0, f"{name} echoed")


def watch(ap):
    w = Watch(mavlink_client(ap), ap.system_id)
    w.wait("SYS_STATUS", lambda m: m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK, 20.0,
           "ready to arm")
    return w


def test_inject_failure_over_udp_gps_link_battery_motor():
    with running_autopilot(INSTANCE, None, None, speedup=SPEEDUP) as ap:
        v = watch(ap)
        assert v.inject(M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_DENIED
        # The refusal's reason (the first of its two 50-char chunks) came before its ACK, as PX4 sends it.
        assert any(text.startswith("Failure injection disabled: set SYS_FAILURE_EN") for _, text in v.texts), v.texts
        v.set_param("SYS_FAILURE_EN", 1, int32=True)
        assert v.inject(M.FAILURE_UNIT_SENSOR_MAG, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_UNSUPPORTED
        assert v.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        assert v.command(M.MAV_CMD_NAV_TAKEOFF) == M.MAV_RESULT_ACCEPTED
        v.wait("HEARTBEAT", lambda m: m.custom_mode == LOITER and m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, 20.0,
               "holding after the takeoff")

        # GPS off: no fix, then the estimator's horizontal position is invalid after EKF2_NOAID_TOUT (5 s)
        assert v.inject(M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_ACCEPTED
        injected_ms = v.time_ms
        v.wait("GPS_RAW_INT", lambda m: m.fix_type == M.GPS_FIX_TYPE_NO_FIX, 3.0, "no fix")
        v.wait("SYS_STATUS", lambda m: not m.onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_GPS, 2.0,
               "GPS unhealthy")
        v.wait("ESTIMATOR_STATUS", lambda m: not m.flags & M.ESTIMATOR_POS_HORIZ_ABS, 10.0, "position invalid")
        lost_after_s = (v.time_ms - injected_ms) / 1e3
        assert 4.5 <= lost_after_s <= 6.5  # 5 s after the last fused sample, seen at ESTIMATOR_STATUS's 1 Hz
        assert v.inject(M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OK) == M.MAV_RESULT_ACCEPTED
        v.wait("ESTIMATOR_STATUS", lambda m: m.flags & M.ESTIMATOR_POS_HORIZ_ABS, 5.0, "position valid again")

        # the MAVLink signal off: nothing is heard (no ACK) until the injection that restores it
        assert v.inject(M.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_ACCEPTED
        assert v.command(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, wall_timeout_s=1.0) is None
        assert v.inject(M.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, M.FAILURE_TYPE_OK) == M.MAV_RESULT_ACCEPTED
        assert v.command(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == M.MAV_RESULT_ACCEPTED

        # a hover empties the pack in SIM_BAT_DRAIN = 20 s: BATTERY_STATUS falls and LOW is said below 15 %
        v.set_param("SIM_BAT_DRAIN", 20.0)
        first = v.wait("BATTERY_STATUS", lambda m: True, BATTERY_PERIOD_S, "battery status")
        low_ms = v.said("Low battery level! Return advised", 25.0)
        # LOW lasts 1.6 s of this drain (15 % to BAT_CRIT_THR's 7 %): a BATTERY_STATUS may already say CRITICAL
        low = v.wait("BATTERY_STATUS", lambda m: m.charge_state in WARNED, BATTERY_PERIOD_S, "LOW or worse")
        assert first.battery_remaining > 60 and low.battery_remaining <= 15
        assert low.voltages[0] < first.voltages[0] and low.current_consumed > first.current_consumed
        assert 400 < low.current_battery < 600  # the tello's 5.1 A at hover, in cA
        assert low_ms > injected_ms

        # a motor off: the vehicle falls, crashes and disarms
        assert v.inject(M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 1) == M.MAV_RESULT_ACCEPTED
        off_ms = v.time_ms
        crash_ms = v.said("Crash: the vehicle hit the floor", 6.0)
        v.wait("HEARTBEAT", lambda m: not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, 2.0, "disarmed")
        assert 1.0 < (crash_ms - off_ms) / 1e3 < 4.0


def test_fail_on_the_command_line_injects_at_its_simulated_time():
    # late enough that the client listens before the first (the process starts before the client binds)
    extra = ["--fail", "battery:wrong@8", "--fail", "gps:off@12"]
    with running_autopilot(CLI_INSTANCE, None, None, speedup=SPEEDUP, extra_args=extra) as ap:
        v = Watch(mavlink_client(ap), ap.system_id)
        battery_ms = v.said("Failure injected: battery wrong", 15.0)
        v.said("Critical battery level! Landing advised", 1.0)
        v.wait("BATTERY_STATUS", lambda m: m.charge_state == M.MAV_BATTERY_CHARGE_STATE_CRITICAL, BATTERY_PERIOD_S,
               "CRITICAL")
        gps_ms = v.said("Failure injected: GPS off", 10.0)
        v.wait("GPS_RAW_INT", lambda m: m.fix_type == M.GPS_FIX_TYPE_NO_FIX, 3.0, "no fix")
    # the newest time_boot_ms before a STATUSTEXT is at most one stream period older than the event
    assert 7.9 <= battery_ms / 1e3 <= 8.5 and 11.9 <= gps_ms / 1e3 <= 12.5
