"""OFFBOARD over real UDP: a pymavlink client streams a figure-eight (position + velocity + acceleration).

The stream is driven by the autopilot's own clock: every LOCAL_POSITION_NED (30 Hz simulated)
is answered with the setpoint for its time_boot_ms, so the rate holds at any speedup. At speedup
10 the default COM_OF_LOSS_T (1 s) would leave this process only 100 ms of wall time to fall
behind on a busy machine, so the test sets it to 3 s over MAVLink first (loss is unit-tested).
"""

import math
import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from tests.autopilot_process import mavlink_client, running_autopilot
from tests.conftest import SHIPPED_MAPS_DIR

INSTANCE = 23
SPEEDUP = 10
LOSS_TIMEOUT_S = 3.0
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
START = (5.0, 5.0, 1.5)
HEIGHT_M = 2.0
SIZE_M = 3.0
PERIOD_S = 16.0
CLIMB_S = 6.0
RAMP_S = 4.0
POS_VEL_ACC = 2048 | 1024  # use position, velocity and acceleration; ignore yaw and yaw rate

pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]


def figure_eight(t_s: float, centre_ned_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration (NED) on a lemniscate SIZE_M wide, flown once per PERIOD_S.

    The phase speeds up smoothly over RAMP_S, so the stream starts from rest without a step.
    """
    w = 2.0 * math.pi / PERIOD_S
    if t_s < RAMP_S:
        x = math.pi * t_s / RAMP_S
        phase = w * (t_s / 2 - RAMP_S / (2 * math.pi) * math.sin(x))
        rate, rate_dot = w * (1 - math.cos(x)) / 2, w * math.pi / (2 * RAMP_S) * math.sin(x)
    else:
        phase, rate, rate_dot = w * (t_s - RAMP_S / 2), w, 0.0
    s1, c1, s2, c2 = math.sin(phase), math.cos(phase), math.sin(2 * phase), math.cos(2 * phase)
    pos = centre_ned_m + SIZE_M * np.array([s1, 0.5 * s2, 0.0])
    vel = SIZE_M * rate * np.array([c1, c2, 0.0])
    acc = SIZE_M * np.array([rate_dot * c1 - rate * rate * s1, rate_dot * c2 - 2 * rate * rate * s2, 0.0])
    return pos, vel, acc


def send(mav, ap, time_ms: int, pos, vel, acc) -> None:
    mav.mav.set_position_target_local_ned_send(time_ms, ap.system_id, 1, mavlink.MAV_FRAME_LOCAL_NED, POS_VEL_ACC,
                                               *pos, *vel, *acc, 0.0, 0.0)


def set_param(mav, ap, name: str, value: float) -> None:
    mav.mav.param_set_send(ap.system_id, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32)
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        echo = mav.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if echo is not None and echo.param_id == name and echo.param_value == pytest.approx(value):
            return
    raise AssertionError(f"no PARAM_VALUE echo for {name}")


def command(mav, ap, cmd: int, *params: float) -> int:
    mav.mav.command_long_send(ap.system_id, 1, cmd, 0, *params, *[0.0] * (7 - len(params)))
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        ack = mav.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if ack is not None and ack.command == cmd:
            return ack.result
    raise AssertionError(f"no COMMAND_ACK for {cmd}")


def test_offboard_flies_a_figure_eight():
    with running_autopilot(INSTANCE, OPEN_MAP, START, speedup=SPEEDUP) as ap:
        mav = mavlink_client(ap)
        assert mav.wait_heartbeat(timeout=5) is not None
        home = mav.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=5)
        centre = np.array([home.x, home.y, home.z - HEIGHT_M])
        set_param(mav, ap, "COM_OF_LOSS_T", LOSS_TIMEOUT_S)
        assert command(mav, ap, mavlink.MAV_CMD_DO_SET_MODE, 1.0, 6.0, 0.0) == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        send(mav, ap, home.time_boot_ms, centre, np.zeros(3), np.zeros(3))
        assert command(mav, ap, mavlink.MAV_CMD_DO_SET_MODE, 1.0, 6.0, 0.0) == mavlink.MAV_RESULT_ACCEPTED
        assert command(mav, ap, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == mavlink.MAV_RESULT_ACCEPTED
        t0_ms, errors, flown = None, [], []
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            msg = mav.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=0.5)
            if msg is None or msg.get_srcSystem() != ap.system_id:
                continue
            t0_ms = msg.time_boot_ms if t0_ms is None else t0_ms
            t_s = (msg.time_boot_ms - t0_ms) / 1e3 - CLIMB_S
            if t_s > RAMP_S + PERIOD_S:
                break
            pos, vel, acc = figure_eight(max(t_s, 0.0), centre) if t_s > 0 else (centre, np.zeros(3), np.zeros(3))
            send(mav, ap, msg.time_boot_ms, pos, vel, acc)
            if t_s > RAMP_S:
                here = np.array([msg.x, msg.y, msg.z])
                errors.append(float(np.linalg.norm(here - figure_eight(t_s, centre)[0])))
                flown.append(here)
        command(mav, ap, mavlink.MAV_CMD_DO_SET_MODE, 1.0, 4.0, 6.0)
        mav.close()
    flown = np.array(flown)
    assert len(errors) > 100, "the figure-eight was not flown in time"
    rms = math.sqrt(sum(e * e for e in errors) / len(errors))
    assert rms < 0.25 and max(errors) < 0.5, (rms, max(errors))
    span = flown.max(axis=0) - flown.min(axis=0)
    assert span[0] > 2 * SIZE_M - 0.3 and span[1] > SIZE_M - 0.3
