"""`treehop-gcs plan` as a user runs it: files with the right headers, gcs.rrd read back, one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest
from rerun.chunk import RrdReader

from sim.geodesy import DEFAULT_HOME
from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.rrd_reader import read_component, rows_on_timeline

pytestmark = pytest.mark.process

WINDOW = SHIPPED_MAPS_DIR / "window.txt"


def treehop_gcs(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs", *args], cwd=PROJECT_ROOT, capture_output=True, text=True,
                          timeout=120)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "run"
    result = treehop_gcs("plan", str(WINDOW), "--seed", "3", "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert "mission:" in result.stdout and "planner best:" in result.stdout
    return out


def test_plan_writes_the_run_folder(run_dir) -> None:
    expected = ["gcs.rrd", "mission.plan", "mission.waypoints", "path.csv", "path_short.csv", "plan.json",
                "trajectory.csv"]
    assert sorted(path.name for path in run_dir.iterdir()) == expected
    assert (run_dir / "trajectory.csv").read_text().splitlines()[0] == "t,x,y,z,vx,vy,vz,ax,ay,az"
    assert (run_dir / "path.csv").read_text().splitlines()[0] == "x,y,z"
    assert (run_dir / "path_short.csv").read_text().splitlines()[0] == "x,y,z"
    assert (run_dir / "mission.waypoints").read_text().startswith("QGC WPL 110\n")
    assert json.loads((run_dir / "mission.plan").read_text())["fileType"] == "Plan"
    stats = json.loads((run_dir / "plan.json").read_text())
    assert stats["seed"] == 3 and stats["start_enu_m"] == [6.0, 1.5, 1.5]  # the map's own start


def test_gcs_rrd_holds_the_plan(run_dir) -> None:
    path = run_dir / "gcs.rrd"
    (recording,) = RrdReader(path).recordings()
    assert recording.application_id == "treehop" and len(recording.recording_id) == 36
    _, half_sizes = read_component(path, "/world/map/obstacles", "Boxes3D:half_sizes")
    assert len(half_sizes) == 1 and len(half_sizes[0]) == 8  # window.txt has 8 blocks
    iterations, trees = rows_on_timeline(path, "/world/plan/tree", "LineStrips3D:strips", "plan_iter")
    assert len(trees) > 10 and len(set(iterations.tolist())) == len(trees)  # one snapshot an iteration
    assert len(trees[-1]) > len(trees[0])  # the tree grew
    _, strips = read_component(path, "/world/plan/trajectory", "LineStrips3D:strips")
    trajectory = np.loadtxt(run_dir / "trajectory.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(np.array(strips[0][0]), trajectory[:, 1:4], atol=1e-5)
    _, arrows = read_component(path, "/world/plan/velocity", "Arrows3D:vectors")
    assert len(arrows[0]) > 5
    for entity, component in [("/world/plan/path_raw", "LineStrips3D:strips"),
                              ("/world/plan/path_short", "LineStrips3D:strips"),
                              ("/plan/best_cost_m", "Scalars:scalars")]:
        assert read_component(path, entity, component)[1], entity


def test_start_inside_an_obstacle_is_one_line_and_exit_2(tmp_path) -> None:
    result = treehop_gcs("plan", str(WINDOW), "--start", "6,6.2,1", "-o", str(tmp_path / "run"))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "window.txt:10" in lines[0] and "Traceback" not in result.stderr
    assert not (tmp_path / "run").exists()


def test_start_within_the_margin_suggests_a_smaller_margin(tmp_path) -> None:
    result = treehop_gcs("plan", str(WINDOW), "--start", "6,5.5,1", "-o", str(tmp_path / "run"))
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert "clearance" in line and "--margin" in line


def test_malformed_goal_flag_is_one_line(tmp_path) -> None:
    result = treehop_gcs("plan", str(WINDOW), "--goal", "1,2", "-o", str(tmp_path / "run"))
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert "--goal '1,2'" in line


def test_iterations_flag_runs_that_many(tmp_path) -> None:
    out = tmp_path / "run"
    result = treehop_gcs("plan", str(WINDOW), "--seed", "1", "--iterations", "700", "-o", str(out))
    assert result.returncode == 0, result.stderr
    stats = json.loads((out / "plan.json").read_text())
    assert stats["iterations"] == 700 and stats["planner"]["converge_iterations"] == 0
    assert "700 iterations" in result.stdout


def test_zero_iterations_is_one_line_and_exit_2(tmp_path) -> None:
    result = treehop_gcs("plan", str(WINDOW), "--iterations", "0", "-o", str(tmp_path / "run"))
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert "--iterations 0 must be at least 1" in line
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("flags, expected_lat_lon", [
    ((), DEFAULT_HOME[:2]),                                   # the spot below the start at PX4's home
    (("--home=-33.8568,151.2153,10",), (-33.8568, 151.2153)),
])
def test_plan_places_the_start_at_home_as_the_autopilot_does(tmp_path, flags, expected_lat_lon) -> None:
    result = treehop_gcs("plan", str(WINDOW), "--iterations", "200", "-o", str(tmp_path), *flags)
    assert result.returncode == 0, result.stderr
    lat, lon, _alt = json.loads((tmp_path / "mission.plan").read_text())["mission"]["plannedHomePosition"]
    assert lat == pytest.approx(expected_lat_lon[0], abs=1e-7) and lon == pytest.approx(expected_lat_lon[1], abs=1e-7)


def test_plan_with_origin_puts_the_maps_origin_there(tmp_path) -> None:
    result = treehop_gcs("plan", str(WINDOW), "--iterations", "200", "--origin", "47.4,8.5,400", "-o", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert json.loads((tmp_path / "plan.json").read_text())["origin"] == [47.4, 8.5, 400.0]
    both = treehop_gcs("plan", str(WINDOW), "--home", "1,2,3", "--origin", "4,5,6", "-o", str(tmp_path / "x"))
    assert both.returncode == 2 and "not allowed with argument" in both.stderr
