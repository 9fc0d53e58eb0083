"""`--fail` as a user types it: a bad value is one line on stderr and exit status 2 before any port is bound
(treehop-autopilot), `treehop-gcs fly --fail` needs a spawned autopilot, and passes each value on to it."""

import pathlib
import subprocess
import sys

import pytest

from gcs.flight.spawn import AutopilotLaunch
from tests.conftest import PROJECT_ROOT, shipped_maps

pytestmark = pytest.mark.process


@pytest.mark.parametrize("value, says", [
    ("gps:off", "expected UNIT:TYPE[:INSTANCE]@SECONDS"),
    ("gps:broken@10", "unknown type 'broken'"),
    ("motor:off:5@10", "no motor 5"),
])
def test_a_bad_fail_value_is_one_line_and_exit_status_2(value, says):
    done = subprocess.run([sys.executable, "-m", "autopilot", "--fail", "gps:off@30", "--fail", value,
                           "--instance", "120"], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stdout == ""
    (line,) = done.stderr.splitlines()
    assert line.startswith(f"treehop-autopilot: error: --fail {value!r}: ") and says in line


def test_gcs_fly_fail_without_a_spawned_autopilot_is_refused():
    done = subprocess.run([sys.executable, "-m", "gcs", "fly", str(shipped_maps()[0]), "--fail", "gps:off@20"],
                          cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    (line,) = done.stderr.splitlines()
    assert "--fail injects failures into a spawned autopilot: add --spawn-autopilot" in line


def test_a_spawned_autopilot_gets_every_fail_value_in_order():
    launch = AutopilotLaunch(pathlib.Path("m.txt"), (1.0, 2.0, 3.0), 120, 10.0, pathlib.Path("run"), "id",
                             failures=("gps:off@20", "motor:off:1@40"))
    argv = launch.argv()
    i = argv.index("--fail")
    assert argv[i:i + 4] == ["--fail", "gps:off@20", "--fail", "motor:off:1@40"]
