"""`tools/bench_sim.py --baseline DIR` times another checkout's bare speed case with that checkout's own bench."""

import subprocess
import sys

import pytest

from tests.conftest import PROJECT_ROOT
from tools.bench_sim import baseline_speed

pytestmark = pytest.mark.process


def test_a_baseline_checkout_reports_its_bare_loops_real_time_factor() -> None:
    # This checkout stands in for the other one: the figure comes from a process running in that tree.
    assert baseline_speed(PROJECT_ROOT, "tello", 0.2, 1) > 0.0


def test_a_baseline_that_is_not_a_checkout_is_refused_before_anything_is_timed(tmp_path) -> None:
    done = subprocess.run([sys.executable, str(PROJECT_ROOT / "tools" / "bench_sim.py"), "--baseline", str(tmp_path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert f"--baseline {tmp_path}: no tools/bench_sim.py there" in done.stderr
    assert done.stdout == ""
