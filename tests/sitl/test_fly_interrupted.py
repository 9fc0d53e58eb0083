"""Ctrl-C during a flight: the ground station lands the vehicle, disarms it, stops its autopilot and exits 130."""

import json
import re
import signal
import subprocess
import time

import pytest

from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv

INSTANCE = 56
INTO_THE_MISSION_S = 2.0
"""How far into the mission, in the vehicle's simulated time, the user presses Ctrl-C (at least)."""
STATUS_LINE = re.compile(r"^item \d+ of \d+ .* t\s+([\d.]+) s$")
"""The flight's own progress line (every few seconds off a terminal), with the vehicle's time."""

pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]


def as_from_a_terminal() -> None:
    """The child as a shell starts it in the foreground, with SIGINT delivered and handled as Python's default.

    Disposition and mask are inherited: in the full suite a worker had SIGINT ignored or blocked by then (the
    interrupt, sent 2 s into the mission, was never acted on), which no user's Ctrl-C meets."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_lands_and_disarms_before_exiting(tmp_path) -> None:
    # The moment comes from the flight's own progress lines, which carry the vehicle's clock: a watcher of its
    # own on the GCS link once saw too little of that clock on CI's busy cores to interrupt before the landing.
    # At real time the 17 s mission lasts 17 s of wall time and the progress lines come every 5 s of it.
    argv = fly_argv(SHIPPED_MAPS_DIR / "window.txt", tmp_path, INSTANCE, speedup=1)
    flight = subprocess.Popen(argv, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              env=FLIGHT_ENV, preexec_fn=as_from_a_terminal)
    lines, mission_start_s = [], None
    deadline_s = time.monotonic() + 120
    try:
        while time.monotonic() < deadline_s and (line := flight.stdout.readline()):
            lines.append(line)
            progress = STATUS_LINE.match(line.strip())
            if progress is None:
                continue
            vehicle_s = float(progress.group(1))
            mission_start_s = vehicle_s if mission_start_s is None else mission_start_s
            if vehicle_s - mission_start_s >= INTO_THE_MISSION_S:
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
