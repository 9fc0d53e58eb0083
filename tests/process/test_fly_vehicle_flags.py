"""`treehop-gcs fly` refuses the vehicle flags it cannot honour before it touches anything: one line on stderr,
exit status 2, no run folder."""

import subprocess
import sys

import pytest

from sim.mavlink import INSTANCE_MAX
from tests.conftest import PROJECT_ROOT, shipped_maps

pytestmark = pytest.mark.process


@pytest.mark.parametrize("flags, says", [
    (["--wind", "3,270"], "--wind sets a spawned autopilot's wind: add --spawn-autopilot"),
    (["--sysid", "255"], "--sysid 255: a vehicle's MAVLink system id is 1 to 254"),
    (["--instance", str(INSTANCE_MAX + 1)], f"--instance {INSTANCE_MAX + 1}: must be in [0, {INSTANCE_MAX}]"),
])
def test_a_vehicle_flag_fly_cannot_honour_is_one_line_and_exit_status_2(tmp_path, flags, says):
    run_dir = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "gcs", "fly", str(shipped_maps()[0]), "--run-dir", str(run_dir),
                           *flags], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    (line,) = done.stderr.splitlines()
    assert says in line
    assert not run_dir.exists()
