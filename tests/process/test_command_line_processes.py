"""The command lines as a user runs them, each in its own process: one-line errors with exit status 2,
no traceback, and the forest generator's reproducible output."""

import subprocess
import sys

import pytest

from sim.world import load_map
from tests.conftest import PROJECT_ROOT

pytestmark = pytest.mark.process

FOREST_SCRIPT = PROJECT_ROOT / "tools" / "make_forest.py"


def test_the_installed_command_prints_no_traceback():
    path = PROJECT_ROOT / "tests" / "fixtures" / "bad_maps" / "two_boundaries.txt"
    result = subprocess.run(
        [sys.executable, "-m", "gcs", "map", "info", str(path)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2
    assert result.stdout == ""
    assert (
        result.stderr
        == f"treehop-gcs map info: error: {path}:3: a second boundary line (the first is on line 1); "
        "a map has exactly one\n"
    )


def test_the_script_writes_the_same_file_for_the_same_seed(tmp_path):
    outputs = []
    for name in ("a.txt", "b.txt"):
        path = tmp_path / name
        subprocess.run(
            [sys.executable, str(FOREST_SCRIPT), "--trees", "12", "--size", "25,15,7", "--seed", "9", "-o", str(path)],
            check=True, timeout=60,
        )
        outputs.append(path.read_text())
    assert outputs[0] == outputs[1]
    world_map = load_map(tmp_path / "a.txt")
    assert len(world_map.blocks) == 24 and world_map.start_enu_m is not None
    assert "--seed 9" in outputs[0].splitlines()[1]


def test_the_script_gives_one_line_errors():
    result = subprocess.run(
        [sys.executable, str(FOREST_SCRIPT), "--size", "30,16"], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2
    assert (
        result.stderr
        == "make_forest.py: error: --size '30,16' is not three finite numbers X,Y,Z in metres (e.g. --size 1.5,2,1.2)\n"
    )
