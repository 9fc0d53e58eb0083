"""What a viewer opening a flown run folder shows, checked without a display from the real .rrd files.

One mission flight on the forest (both real processes over loopback UDP), then: the layout sent last
selects the flight on sim_time and ranges every plot over it; the tree and the plan are on sim_time
from its first instant; neither file carries a stray timeline; the tracking error exists only while
the trajectory was followed (never the 1.25 m at rest before take-off or 1.75 m after landing).
"""

import json
import pathlib
import subprocess

import numpy as np
import pytest

from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv
from tests.rrd_reader import active_blueprint, read_component, rows_on_timeline, timelines

INSTANCE = 58
FLIGHT_TIMEOUT_S = 240
# The ground station marks take-off at the arm command's acknowledgement and landed when a heartbeat (1 Hz)
# says disarmed; the autopilot logs its armed state every 20 ms.
FLIGHT_EDGE_TOLERANCE_NS = 1_100_000_000
MARGIN_M = 0.5

pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    folder = tmp_path_factory.mktemp("recording-layout")
    argv = fly_argv(SHIPPED_MAPS_DIR / "forest.txt", folder, INSTANCE, "--seed", "1", speedup=20)
    result = subprocess.run(argv, cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=FLIGHT_TIMEOUT_S,
                            env=FLIGHT_ENV)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return folder


def armed_span_ns(run_dir: pathlib.Path) -> tuple[int, int]:
    """First and last sim_time at which the autopilot logged itself armed."""
    times, rows = read_component(run_dir / "autopilot.rrd", "/autopilot/armed", "Scalars:scalars", "sim_time")
    armed = times[np.array([row[0] for row in rows]) > 0.5]
    return int(armed[0]), int(armed[-1])


def test_the_layout_opens_on_the_flight(run_dir: pathlib.Path) -> None:
    layout = active_blueprint(run_dir / "gcs.rrd")
    assert layout[("/time_panel", "TimePanelBlueprint:timeline")] == [["sim_time"]]
    ((selection,),) = layout[("/time_panel", "TimePanelBlueprint:time_selection")]
    flight_ns = (selection["min"], selection["max"])
    armed_ns = armed_span_ns(run_dir)
    assert abs(flight_ns[0] - armed_ns[0]) < FLIGHT_EDGE_TOLERANCE_NS
    assert abs(flight_ns[1] - armed_ns[1]) < FLIGHT_EDGE_TOLERANCE_NS
    summary = json.loads((run_dir / "summary.json").read_text())
    assert (flight_ns[1] - flight_ns[0]) * 1e-9 == pytest.approx(summary["flight_time_s"], abs=1e-6)
    axes = [rows for (entity, name), rows in layout.items() if name == "TimeAxis:view_range"]
    plots = [rows for (entity, name), rows in layout.items() if name == "ViewBlueprint:class_identifier"
             and rows == [["TimeSeries"]]]
    assert len(plots) >= 9 and len(axes) == len(plots)
    assert all(rows == [[{"start": flight_ns[0], "end": flight_ns[1]}]] for rows in axes)
    trail = layout[next(key for key in layout if key[0].endswith("/overrides/world/vehicle_trail/visualizers"))]
    assert trail == [[{"timeline": "sim_time", "range": {"start": flight_ns[0], "end": flight_ns[1]}}]]
    names = {rows[0][0] for (entity, name), rows in layout.items() if name == "ViewBlueprint:display_name"}
    assert {"position north, m", "velocity down, m/s", "tracking error, m"} <= names


def test_the_eye_frames_the_whole_route(run_dir: pathlib.Path) -> None:
    layout = active_blueprint(run_dir / "gcs.rrd")
    ((target,),) = next(rows for (entity, name), rows in layout.items() if name == "EyeControls3D:look_target")
    ((eye,),) = next(rows for (entity, name), rows in layout.items() if name == "EyeControls3D:position")
    route = np.loadtxt(run_dir / "trajectory.csv", delimiter=",", skiprows=1)[:, 1:4]
    np.testing.assert_allclose(target, (route.min(axis=0) + route.max(axis=0)) / 2, atol=1e-5)
    span_m = float(np.max(route.max(axis=0) - route.min(axis=0)))
    assert np.linalg.norm(np.subtract(eye, target)) > span_m and eye[2] > route[:, 2].max()


def test_the_tree_and_the_plan_are_on_the_default_timeline(run_dir: pathlib.Path) -> None:
    gcs_rrd = run_dir / "gcs.rrd"
    times, strips = rows_on_timeline(gcs_rrd, "/world/plan/tree", "LineStrips3D:strips", "sim_time")
    growth, snapshots = rows_on_timeline(gcs_rrd, "/world/plan/tree", "LineStrips3D:strips", "plan_iter")
    assert times.tolist() == [0], "the finished tree at sim_time 0"
    assert len(growth) > 10 and np.all(np.diff(growth) > 0), "the growth stays on plan_iter"
    assert strips[0] == snapshots[-1] and len(strips[0]) > len(snapshots[0])
    for entity in ("/world/plan/trajectory", "/world/plan/path_short", "/world/map/obstacles"):
        static_times, rows = read_component(gcs_rrd, entity, entity_component(entity), "sim_time")
        assert len(rows) == 1 and len(static_times) == 0, f"{entity} is static, so on every timeline"
    _, colours = read_component(gcs_rrd, "/world/map/obstacles", "Boxes3D:colors")
    assert all(colour & 0xFF < 255 for colour in colours[0]), "obstacles are translucent"


def entity_component(entity: str) -> str:
    return "Boxes3D:half_sizes" if entity.startswith("/world/map") else "LineStrips3D:strips"


def test_no_stray_timeline(run_dir: pathlib.Path) -> None:
    assert timelines(run_dir / "autopilot.rrd") == {"sim_time"}
    assert timelines(run_dir / "gcs.rrd") == {"sim_time", "plan_iter"}


def test_tracking_error_only_while_the_trajectory_is_followed(run_dir: pathlib.Path) -> None:
    times, rows = read_component(run_dir / "gcs.rrd", "/gcs/tracking_error_m", "Scalars:scalars", "sim_time")
    errors_m = np.array([row[0] for row in rows])
    armed_ns = armed_span_ns(run_dir)
    assert len(times) > 100
    # Following starts once the vehicle holds at the start height and ends where the landing begins.
    assert times[0] > armed_ns[0] and times[-1] < armed_ns[1]
    assert errors_m.max() < MARGIN_M, "a sample at rest on the ground (1.25 m below the start, 1.75 m at the goal)"
    summary = json.loads((run_dir / "summary.json").read_text())
    # The plot measures the positions the ground station heard (the estimate), the summary the truth; a distance
    # moves by at most as much as the point, so the two maxima differ by at most the estimator's largest error
    # (plus 5 cm: the truth is sampled at other instants than the telemetry, at up to 2 m/s x 20 ms apart).
    assert summary["figures_from"] == "truth"
    bound_m = summary["tracking_max_m"] + summary["estimator_error_max_m"] + 0.05
    assert errors_m.max() <= bound_m, "the summary's distances, over the same part"


def test_desired_and_actual_have_their_own_colours(run_dir: pathlib.Path) -> None:
    _, styles = read_component(run_dir / "autopilot.rrd", "/autopilot/position/north", "SeriesLines:colors")
    desired, actual = styles[0]
    assert desired != actual
