"""`treehop-gcs fly --link-drop 20 --link-jitter 25`: the whole flight through the in-process relay, LP(20, 25).

Mission mode uploads, verifies, flies and lands at the goal. Offboard mode keeps its stream at
50 Hz of the vehicle's time through the loss (PX4 leaves OFFBOARD only after COM_OF_LOSS_T = 1 s
without a setpoint), and every command the flight depends on is answered or seen to take effect.
A link outage longer than the vehicle's COM_DL_LOSS_T makes it run NAV_DLL_ACT (return), which
the ground station reports in one line, in summary.json, and with exit status 1.
Every figure asserted is in the vehicle's simulated time, so a busy machine changes none of them.
"""

import json
import pathlib
import re
import subprocess

import pytest

from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv

pytestmark = pytest.mark.sitl

OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
FLIGHT_TIMEOUT_S = 300
MISSION_INSTANCE, OFFBOARD_INSTANCE, OUTAGE_INSTANCE = 72, 150, 151
OFFBOARD_SPEEDUP = 4.0  # a 1 s setpoint timeout is 250 ms of wall time: room for a busy machine's pauses
NEAR_GOAL = ("--goal", "20,15,3")  # a short offboard trajectory (12 m east, 10 m north of the start)
LP_20_25 = ("--link-drop", "20", "--link-jitter", "25")
COM_OF_LOSS_T_MS = 1000
COM_DL_LOSS_T_S = 5.0
NAV_DLL_ACT_RETURN = 2
HOME_M = 1.0  # a return lands within this of home
STREAM_LINE = re.compile(r"offboard stream: (\d+) setpoints at ([\d.]+) Hz, the longest gap (\d+) ms")


def fly(run_dir: pathlib.Path, instance: int, *extra: str, mode: str = "mission",
        speedup: float = 10.0) -> subprocess.CompletedProcess:
    argv = fly_argv(OPEN_MAP, run_dir, instance, "--seed", "1", *extra, mode=mode, speedup=speedup)
    return subprocess.run(argv, cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=FLIGHT_TIMEOUT_S,
                          env=FLIGHT_ENV)


def relay_line(stdout: str) -> str:
    return next(line for line in stdout.splitlines() if line.startswith("link LP("))


@pytest.mark.instances(MISSION_INSTANCE)
@pytest.mark.parametrize("seed", (1, 2, 3))
def test_a_mission_over_lp_20_25_reaches_the_goal(seed: int, tmp_path: pathlib.Path) -> None:
    result = fly(tmp_path, MISSION_INSTANCE, *LP_20_25, "--link-seed", str(seed))
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached_goal"] and summary["collisions"] == 0 and summary["failover"] is None, summary
    assert "link: LP(20, 25) seed" in result.stdout
    assert " drop 0 " not in relay_line(result.stdout) + " ", f"the relay lost nothing: {relay_line(result.stdout)}"


@pytest.mark.instances(OFFBOARD_INSTANCE)
def test_offboard_over_lp_20_25_keeps_its_stream_and_reaches_the_goal(tmp_path: pathlib.Path) -> None:
    result = fly(tmp_path, OFFBOARD_INSTANCE, *LP_20_25, "--link-seed", "1", *NEAR_GOAL, mode="offboard",
                 speedup=OFFBOARD_SPEEDUP)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached_goal"] and summary["failover"] is None, summary
    stream = STREAM_LINE.search(result.stderr)
    assert stream is not None, result.stderr[-2000:]
    setpoints, rate_hz, longest_gap_ms = int(stream[1]), float(stream[2]), int(stream[3])
    assert rate_hz >= 45.0 and setpoints >= 45 * 10, stream[0]  # 50 Hz of the vehicle's time, as sent
    assert longest_gap_ms < COM_OF_LOSS_T_MS / 2, stream[0]


@pytest.mark.instances(OUTAGE_INSTANCE)
def test_an_outage_longer_than_com_dl_loss_t_is_reported_with_the_vehicles_return(tmp_path: pathlib.Path) -> None:
    run_dir = tmp_path / "run"
    state = tmp_path / "state" / f"instance-{OUTAGE_INSTANCE}"  # the spawned autopilot's state folder
    state.mkdir(parents=True)
    (state / "params.json").write_text(json.dumps(
        {"params": {"NAV_DLL_ACT": NAV_DLL_ACT_RETURN, "COM_DL_LOSS_T": COM_DL_LOSS_T_S}}))
    # 14 s of simulated time without the link, 15 s into the trajectory (some 25 m from home): the vehicle
    # holds after COM_OF_LOSS_T, returns after COM_DL_LOSS_T, and when the link is back it is returning
    # (RTL) or, home already, landing there (RTL's last phase, LAND).
    result = fly(run_dir, OUTAGE_INSTANCE, "--link-outage", "15,14", mode="offboard", speedup=OFFBOARD_SPEEDUP)
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]
    error = result.stderr.strip().splitlines()[-1]
    # 3.5 s of wall time at 4x: the ground station may have declared the link lost (3 s without a heartbeat,
    # "link lost, then regained: ...") or seen the mode change first; either way it says what the vehicle did.
    assert error.startswith("treehop-gcs fly: error: flight failed: "), result.stderr[-3000:]
    failover = json.loads((run_dir / "summary.json").read_text())["failover"]
    returning = failover["mode"] == "RTL" or (failover["mode"] == "LAND" and failover["from_home_m"] < HOME_M)
    assert failover["left"] == "OFFBOARD" and returning and failover["armed"], failover
    assert f"the vehicle left OFFBOARD for {failover['mode']}" in error, error
    assert failover["link_gap_s"] > COM_DL_LOSS_T_S, failover  # the vehicle's time without a word from it
    assert " cut " in relay_line(result.stdout), relay_line(result.stdout)


@pytest.mark.instances(MISSION_INSTANCE)
def test_a_relay_without_a_spawned_autopilot_is_refused_in_one_line(tmp_path: pathlib.Path) -> None:
    argv = [a for a in fly_argv(OPEN_MAP, tmp_path, MISSION_INSTANCE, *LP_20_25) if a != "--spawn-autopilot"]
    result = subprocess.run(argv, cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=60, env=FLIGHT_ENV)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "--spawn-autopilot" in result.stderr
