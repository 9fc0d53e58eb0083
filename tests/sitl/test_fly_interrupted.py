"""Ctrl-C during a flight: the ground station lands the vehicle, disarms it, stops its autopilot and exits 130."""

import json
import signal
import subprocess
import time

import pytest

from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv

pytestmark = pytest.mark.sitl

INSTANCE = 56


def test_ctrl_c_lands_and_disarms_before_exiting(tmp_path) -> None:
    argv = fly_argv(SHIPPED_MAPS_DIR / "window.txt", tmp_path, INSTANCE, speedup=10)
    flight = subprocess.Popen(argv, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              env=FLIGHT_ENV)
    lines = []
    deadline_s = time.monotonic() + 120
    try:
        while time.monotonic() < deadline_s and (line := flight.stdout.readline()):
            lines.append(line)
            if line.startswith("mission started"):
                time.sleep(0.5)  # a few simulated seconds into the mission
                flight.send_signal(signal.SIGINT)
                break
        output = "".join(lines) + flight.communicate(timeout=90)[0]
    finally:
        if flight.poll() is None:
            flight.kill()
    assert flight.returncode == 130, output[-3000:]
    assert "the vehicle landed and disarmed" in output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert not summary["reached_goal"] and summary["collisions"] == 0 and summary["interrupted"] is True
    # What was flown is measured, up to where the vehicle was when the ground station stopped listening.
    for figure in ("flight_time_s", "flown_length_m", "tracking_rms_m", "tracking_max_m", "final_distance_m",
                   "achieved_speedup"):
        assert summary[figure] is not None and 0 < summary[figure] < 1000, (figure, summary)
    assert "stopped at" in (tmp_path / "autopilot.log").read_text()
