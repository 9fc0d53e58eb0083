"""`treehop-gcs fly` meeting a failsafe (real processes, real UDP): an autopilot whose GF_MAX_HOR_DIST is shorter
than the flight holds at the fence; the ground station shows the failsafe as it arrives, stops and exits 1 with it
as the one-line reason, and summary.json lists it among its events."""

import json
import subprocess
import sys

import pytest

from sim.mavlink.ports import GCS_REMOTE_PORT
from tests.autopilot_process import running_autopilot
from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV

FOREST = SHIPPED_MAPS_DIR / "forest.txt"
START_ENU_M = (2.0, 8.0, 1.5)
INSTANCE = 101
pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE, ports=(GCS_REMOTE_PORT,))]
TIMEOUT_S = 120


def test_a_geofence_failsafe_ends_the_flight_with_its_reason(tmp_path) -> None:
    params = tmp_path / "fence.params"
    params.write_text(f"{INSTANCE + 1}\t1\tGF_MAX_HOR_DIST\t6.0\t9\n")
    with running_autopilot(INSTANCE, FOREST, START_ENU_M, speedup=5, extra_args=["--params", str(params)]):
        result = subprocess.run([sys.executable, "-m", "gcs", "fly", str(FOREST), "--instance", str(INSTANCE),
                                 "--mode", "offboard", "--seed", "1", "--run-dir", str(tmp_path / "run")],
                                cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=TIMEOUT_S, env=FLIGHT_ENV)
    assert result.returncode == 1, result.stdout[-2000:] + result.stderr
    last_line = result.stderr.strip().splitlines()[-1]  # the status lines before it go to stderr too
    assert last_line.startswith("treehop-gcs fly: error: flight failed: the vehicle failed safe: "
                                "Failsafe activated: Geofence breached:"), result.stderr
    assert last_line.endswith("beyond GF_MAX_HOR_DIST (6 m from home) (Hold)"), last_line
    assert "vehicle: Failsafe activated: Geofence breached:" in result.stdout + result.stderr
    events = json.loads((tmp_path / "run" / "summary.json").read_text())["events"]
    failsafes = [e for e in events if e["text"].startswith("Failsafe activated: Geofence breached")]
    assert failsafes and failsafes[0]["severity"] == "CRITICAL" and failsafes[0]["time_s"] > 0.0
