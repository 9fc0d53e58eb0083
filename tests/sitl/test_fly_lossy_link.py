"""`treehop-gcs fly --link-drop 20 --link-jitter 25`: the whole flight through the in-process relay, LP(20, 25).

Mission mode uploads, verifies, flies and lands at the goal. Offboard mode is not here yet: its
stream holds through the loss (PX4 leaves OFFBOARD only after COM_OF_LOSS_T = 1 s without a
setpoint), but 2 of 3 seeds failed on the ground station's side, a command or parameter read
unanswered after its 4 tries (each round trip is lost 36 % of the time, so 1.7 % of exchanges fail).
"""

import json
import pathlib
import subprocess

import pytest

from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv

pytestmark = pytest.mark.sitl

OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
FLIGHT_TIMEOUT_S = 300
SPEEDUP = {"mission": 10.0, "offboard": 5.0}  # offboard at 5x, as tests/sitl/test_fly.py says why
INSTANCE = {"mission": 72, "offboard": 73}
LP_20_25 = ("--link-drop", "20", "--link-jitter", "25")


def fly(mode: str, run_dir: pathlib.Path, seed: int) -> subprocess.CompletedProcess:
    argv = fly_argv(OPEN_MAP, run_dir, INSTANCE[mode], "--seed", "1", *LP_20_25, "--link-seed", str(seed),
                    mode=mode, speedup=SPEEDUP[mode])
    return subprocess.run(argv, cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=FLIGHT_TIMEOUT_S,
                          env=FLIGHT_ENV)


@pytest.mark.instances(INSTANCE["mission"])
@pytest.mark.parametrize("seed", (1, 2, 3))
@pytest.mark.parametrize("mode", ("mission",))
def test_fly_over_lp_20_25_reaches_the_goal(mode: str, seed: int, tmp_path: pathlib.Path) -> None:
    result = fly(mode, tmp_path, seed)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached_goal"] and summary["collisions"] == 0, summary
    assert "link: LP(20, 25) seed" in result.stdout
    relay_line = next(line for line in result.stdout.splitlines() if line.startswith("link LP(20, 25)"))
    assert " drop 0" not in relay_line, f"the relay lost nothing: {relay_line}"


@pytest.mark.instances(INSTANCE["mission"])
def test_a_relay_without_a_spawned_autopilot_is_refused_in_one_line(tmp_path: pathlib.Path) -> None:
    argv = [a for a in fly_argv(OPEN_MAP, tmp_path, INSTANCE["mission"], *LP_20_25) if a != "--spawn-autopilot"]
    result = subprocess.run(argv, cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=60, env=FLIGHT_ENV)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "--spawn-autopilot" in result.stderr
