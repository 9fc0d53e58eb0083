"""What a flight leaves in --run-dir: a .tlog pymavlink and mavlogdump.py read, and an autopilot.rrd that reads back."""

import os
import pathlib
import subprocess
import sys
import time

import numpy as np
import pyarrow as pa
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink
from rerun.chunk import RrdReader

from tests.autopilot_process import mavlink_client, running_autopilot, send_command
from tests.conftest import SHIPPED_MAPS_DIR

M = mavlink
INSTANCE = 12
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
RECORDING_ID = "treehop-test-recording"

pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A short flight: arm, take off, hold, then SIGTERM."""
    run = tmp_path_factory.mktemp("run")
    with running_autopilot(INSTANCE, OPEN_MAP, (5.0, 5.0, 1.5), speedup=20, run_dir=run,
                           extra_args=["--rerun-recording-id", RECORDING_ID]) as ap:
        mav = mavlink_client(ap)
        mav.wait_heartbeat(timeout=5)
        assert send_command(mav, ap.system_id, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0].result == M.MAV_RESULT_ACCEPTED
        assert send_command(mav, ap.system_id, M.MAV_CMD_NAV_TAKEOFF)[0].result == M.MAV_RESULT_ACCEPTED
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            position = mav.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=1)
            if position is not None and position.relative_alt > 2300:
                break
        mav.close()
        summary = ap.stop()
    assert "stopped at" in summary
    return run


def test_the_tlog_holds_both_directions_in_order(run_dir):
    log = mavutil.mavlink_connection(str(run_dir / "flight.tlog"), dialect="common")
    seen, stamps = [], []
    while (msg := log.recv_match(blocking=False)) is not None:
        seen.append((msg.get_type(), msg.get_srcSystem()))
        stamps.append(msg._timestamp)
    assert ("COMMAND_LONG", 245) in seen and ("COMMAND_ACK", INSTANCE + 1) in seen
    assert ("HEARTBEAT", INSTANCE + 1) in seen and ("GLOBAL_POSITION_INT", INSTANCE + 1) in seen
    assert np.all(np.diff(stamps) >= 0) and abs(stamps[0] - time.time()) < 3600


def test_mavlogdump_prints_the_tlog(run_dir):
    tool = pathlib.Path(sys.executable).with_name("mavlogdump.py")
    done = subprocess.run([sys.executable, str(tool), "--types", "COMMAND_ACK", str(run_dir / "flight.tlog")],
                          capture_output=True, text=True, timeout=60, env={**os.environ, "MAVLINK20": "1"})
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert lines and all("COMMAND_ACK" in line for line in lines)
    assert any("'command': 400" in line or "command : 400" in line for line in lines)


def read_component(path, entity, component):
    times, rows = [], []
    for chunk in RrdReader(path).stream().filter(content=entity, components=component):
        batch = chunk.to_record_batch()
        rows += batch.column(component).to_pylist()
        if "sim_time" in batch.schema.names:
            times += batch.column("sim_time").cast(pa.int64()).to_pylist()
    order = np.argsort(times, kind="stable") if times else np.arange(len(rows))
    return np.asarray(times)[order] if times else np.asarray([]), [rows[i] for i in order]


def test_the_rrd_reads_back_with_pose_series_and_events(run_dir):
    path = str(run_dir / "autopilot.rrd")
    (recording,) = RrdReader(path).recordings()
    assert (recording.application_id, recording.recording_id) == ("treehop", RECORDING_ID)
    times, translations = read_component(path, "/world/vehicle", "Transform3D:translation")
    assert len(translations) > 100 and np.all(np.diff(times) > 0)
    assert max(t[0][2] for t in translations) > 2.3  # ENU z up: the takeoff climbed
    _, heights = read_component(path, "/autopilot/position/down", "Scalars:scalars")
    assert len(heights) == len(translations) and len(heights[0]) == 2  # desired, actual
    _, events = read_component(path, "/autopilot/events", "TextLog:text")
    texts = [row[0] for row in events]
    assert "Armed" in texts and any(t.startswith("Takeoff to") for t in texts)
    _, modes = read_component(path, "/autopilot/mode", "TextLog:text")
    assert [row[0] for row in modes][:2] == ["LOITER", "TAKEOFF"]
    _, body = read_component(path, "/world/vehicle/body", "Boxes3D:half_sizes")
    assert len(body) == 1


def test_the_tlog_records_each_packet_once_with_its_link(run_dir):
    log = mavutil.mavlink_connection(str(run_dir / "flight.tlog"), dialect="common")
    takeoff_texts, command_links = [], set()
    while (msg := log.recv_match(blocking=False)) is not None:
        if msg.get_type() == "STATUSTEXT" and msg.text.startswith("Takeoff to"):
            takeoff_texts.append(msg._link)
        elif msg.get_type() == "COMMAND_LONG":
            command_links.add(msg._link)
    # The STATUSTEXT went out on both links and is recorded once; the commands came in on the API link (1).
    assert takeoff_texts == [0] and command_links == {1}
