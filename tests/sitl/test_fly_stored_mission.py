"""A mission stored by an earlier flight on another map (one state folder per instance, beside the run folders).

On the new map it lies outside the fence, so the vehicle's pre-arm checks fail, as PX4's do for an infeasible
mission. The ground station used to wait for those checks before anything else and time out after 20 s with
no reason. Now a mission flight uploads its own mission (which replaces the stored one) and flies; an
offboard flight asks to arm after 5 s and fails with the vehicle's reason.
"""

import pathlib
import subprocess

import pytest

from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv

INSTANCE = 185
pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]

SPEEDUP = 20.0
OFFBOARD_SPEEDUP = 3.0
TIMEOUT_S = 240


def fly(map_name: str, run_dir: pathlib.Path, mode: str, speedup: float) -> subprocess.CompletedProcess:
    argv = fly_argv(SHIPPED_MAPS_DIR / map_name, run_dir, INSTANCE, "--seed", "1", mode=mode, speedup=speedup)
    return subprocess.run(argv, cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=TIMEOUT_S, env=FLIGHT_ENV)


def test_a_mission_stored_on_another_map_is_replaced_or_named(tmp_path: pathlib.Path) -> None:
    first = fly("open.txt", tmp_path / "open", "mission", SPEEDUP)
    assert first.returncode == 0, first.stdout[-2000:] + first.stderr[-2000:]
    assert (tmp_path / "state" / f"instance-{INSTANCE}" / "mission.bin").exists()

    offboard = fly("forest.txt", tmp_path / "forest-offboard", "offboard", OFFBOARD_SPEEDUP)
    assert offboard.returncode == 1, offboard.stdout[-2000:] + offboard.stderr[-2000:]
    error = offboard.stderr.strip().splitlines()[-1]
    assert "arming" in error and "Preflight Fail: Mission item" in error and "outside geofence" in error, error

    mission = fly("forest.txt", tmp_path / "forest-mission", "mission", SPEEDUP)
    assert mission.returncode == 0, mission.stdout[-2000:] + mission.stderr[-2000:]
