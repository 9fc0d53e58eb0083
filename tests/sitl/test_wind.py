"""Wind, sensor noise and the estimator through the real autopilot process over UDP.

Bad --wind is one line and exit status 2; GPS_RAW_INT carries the receiver's noisy 3D fix;
PARAM_SET SIM_WIND_SPD during a hover pushes the vehicle off and it comes back (timed on the
autopilot's simulated clock, time_boot_ms); `treehop-gcs fly --wind 5,...` reaches the goal and
summary.json carries the wind, the estimator's error and the truth-based tracking.
"""

import json
import math
import subprocess

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import FlightMode
from tests.autopilot_process import autopilot_command, mavlink_client, running_autopilot, send_command
from tests.conftest import PROJECT_ROOT, shipped_maps
from tests.flight_process import FLIGHT_ENV, fly_argv

pytestmark = pytest.mark.sitl

M = mavlink
INSTANCE = 18
FLIGHT_INSTANCE = 59
LOITER_CUSTOM_MODE = FlightMode.LOITER.custom_mode


@pytest.mark.instances(INSTANCE)
@pytest.mark.parametrize("wind", ["-1,90", "nan,90", "3,400", "3,90,11", "3", "fast,90"])
def test_a_bad_wind_is_one_line_and_exit_status_2(wind):
    done = subprocess.run(autopilot_command(INSTANCE, None, None, 5.0, extra_args=[f"--wind={wind}"]),
                          cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=30)
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert "--wind" in line


@pytest.mark.instances(INSTANCE)
def test_gps_raw_int_shows_a_noisy_3d_fix():
    with running_autopilot(INSTANCE, None, None, speedup=5.0) as ap:
        mav = mavlink_client(ap)
        # Before the receiver's first sample the stream reports NO_FIX, as PX4's does.
        wait_for(mav, "GPS_RAW_INT", lambda m: m.fix_type == M.GPS_FIX_TYPE_3D_FIX)
        samples = {}
        while len(samples) < 20:  # 20 receiver samples (the stream may repeat one: it reports the latest)
            msg = mav.recv_match(type="GPS_RAW_INT", blocking=True, timeout=5)
            assert msg is not None
            samples[msg.time_usec] = msg
        fixes = list(samples.values())
    assert all(m.fix_type == M.GPS_FIX_TYPE_3D_FIX and m.satellites_visible >= 8 for m in fixes)
    assert all(m.h_acc > 0 and m.v_acc > 0 for m in fixes)
    # Standing still on the ground, the reported position still wanders: the receiver's noise.
    assert len({(m.lat, m.lon) for m in fixes}) >= 18
    spread_m = np.std([m.lat for m in fixes]) * 1e-7 * 111_320.0
    assert 0.02 < spread_m < 1.0


def wait_for(mav, msg_type, condition, timeout_s=30.0):
    """The first msg_type for which condition holds (a bound on messages read, not a timing assertion)."""
    for _ in range(int(timeout_s * 200)):
        msg = mav.recv_match(type=msg_type, blocking=True, timeout=1)
        if msg is not None and condition(msg):
            return msg
    raise AssertionError(f"no {msg_type} met the condition")


def positions_for(mav, seconds, start_ms):
    """LOCAL_POSITION_NED (the estimate) as (time_boot_ms, n, e, d) for `seconds` of simulated time."""
    rows = []
    while not rows or rows[-1][0] < start_ms + seconds * 1000:
        msg = mav.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=5)
        assert msg is not None
        rows.append((msg.time_boot_ms, msg.x, msg.y, msg.z))
    return np.array(rows)


@pytest.mark.instances(INSTANCE)
def test_param_set_wind_during_a_hover_moves_the_vehicle_and_it_recovers():
    with running_autopilot(INSTANCE, None, None, speedup=5.0) as ap:
        mav = mavlink_client(ap)
        wait_for(mav, "SYS_STATUS", lambda m: m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK)
        ack, _ = send_command(mav, ap.system_id, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        ack, _ = send_command(mav, ap.system_id, M.MAV_CMD_NAV_TAKEOFF)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        wait_for(mav, "EXTENDED_SYS_STATE", lambda m: m.landed_state == M.MAV_LANDED_STATE_IN_AIR)
        wait_for(mav, "HEARTBEAT", lambda m: m.get_srcSystem() == ap.system_id and m.custom_mode == LOITER_CUSTOM_MODE)
        settle = positions_for(mav, 3.0, wait_for(mav, "LOCAL_POSITION_NED", lambda m: True).time_boot_ms)
        hold = settle[-50:, 1:].mean(axis=0)
        mav.mav.param_set_send(ap.system_id, 1, b"SIM_WIND_SPD", 8.0, M.MAV_PARAM_TYPE_REAL32)
        echo = wait_for(mav, "PARAM_VALUE", lambda m: m.param_id == "SIM_WIND_SPD")
        assert echo.param_value == 8.0
        after = positions_for(mav, 15.0, int(settle[-1, 0]))
    offset_m = np.linalg.norm(after[:, 1:] - hold, axis=1)
    assert offset_m.max() > 0.15  # blown downwind (north: the wind comes from SIM_WIND_DIR 180, the south)
    assert after[np.argmax(offset_m), 1] > hold[0]
    last_s = after[:, 0] >= after[-1, 0] - 1000
    assert np.linalg.norm(after[last_s, 1:].mean(axis=0) - hold) < 0.15  # back on its setpoint


@pytest.mark.instances(FLIGHT_INSTANCE)
def test_a_mission_in_5_mps_wind_reaches_the_goal(tmp_path):
    map_path = shipped_maps()[0]
    run_dir = tmp_path / "run"
    done = subprocess.run(fly_argv(map_path, run_dir, FLIGHT_INSTANCE, "--seed", "1", "--wind", "5,270,0.5"),
                          cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=300, env=FLIGHT_ENV)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["reached_goal"] and summary["collisions"] == 0
    assert summary["figures_from"] == "truth"
    assert summary["wind"] == {"speed_mps": 5.0, "from_deg": 270.0, "turbulence_mps": 0.5}
    assert 0.0 < summary["estimator_error_rms_m"] <= summary["estimator_error_max_m"] < 1.0
    assert math.isfinite(summary["tracking_rms_m"]) and summary["min_clearance_m"] > 0.0
