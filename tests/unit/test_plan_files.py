"""Plan files: .plan and QGC WPL 110 round trips and what other tools require, the run folder's files."""

import json
import math

import numpy as np
import pytest

from gcs.mission.plan_file import plan_document, read_plan, write_plan
from gcs.mission.wpl_file import read_wpl, write_wpl
from gcs.planning import PlanOptions, plan_flight
from gcs.run_folder import write_plan_files
from sim.errors import UserError
from sim.mavlink import MissionItem
from sim.world import load_map
from tests.conftest import SHIPPED_MAPS_DIR

pytestmark = pytest.mark.unit

HOME = (47.397742, 8.545594, 488.0)


@pytest.fixture(scope="module")
def plan():
    world_map = load_map(SHIPPED_MAPS_DIR / "open.txt")
    return plan_flight(world_map, world_map.start_enu_m, world_map.goal_enu_m, PlanOptions(max_iterations=500))


def same_items(a: list[MissionItem], b: list[MissionItem]) -> bool:
    def key(item: MissionItem) -> tuple:
        return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in (
            item.seq, item.frame, item.command, item.current, item.autocontinue, item.param1, item.param2,
            item.param3, item.param4, item.x, item.y, item.z, item.mission_type))
    return [key(i) for i in a] == [key(i) for i in b]


def test_plan_file_round_trip(plan, tmp_path) -> None:
    path = tmp_path / "mission.plan"
    write_plan(path, plan.mission_items, HOME, 2.0)
    read = read_plan(path)
    assert same_items(read.items, plan.mission_items)
    assert read.planned_home == HOME


def test_plan_document_has_what_qgc_and_mavsdk_require(plan) -> None:
    document = json.loads(json.dumps(plan_document(plan.mission_items, HOME, 2.0)))
    assert document["fileType"] == "Plan" and document["version"] == 1
    assert document["geoFence"]["version"] == 2 and document["rallyPoints"]["version"] == 2
    mission = document["mission"]
    assert mission["version"] == 2 and mission["firmwareType"] == 12 and mission["vehicleType"] == 2
    takeoff = mission["items"][0]
    assert (
        takeoff["command"] == 22
        and takeoff["frame"] == 3
        and takeoff["params"][3] is None
        and len(takeoff["params"]) == 7
    )
    assert [item["doJumpId"] for item in mission["items"]] == list(range(1, len(mission["items"]) + 1))


def test_wpl_round_trip_and_format(plan, tmp_path) -> None:
    path = tmp_path / "mission.waypoints"
    write_wpl(path, plan.mission_items)
    assert same_items(read_wpl(path), plan.mission_items)
    lines = path.read_text().splitlines()
    assert lines[0] == "QGC WPL 110" and len(lines) == len(plan.mission_items) + 1
    assert all(len(line.split("\t")) == 12 for line in lines[1:])
    assert lines[1].split("\t")[:4] == ["0", "1", "3", "22"]


def test_wpl_reader_accepts_a_mavproxy_file_with_comments_and_blank_lines(tmp_path) -> None:
    path = tmp_path / "mavproxy.txt"
    path.write_text(
        "QGC WPL 110\n# home\n"
        "0\t1\t0\t16\t0.000000\t0.000000\t0.000000\t0.000000\t-35.363262\t149.165237\t583.429993\t1\n\n"
        "1\t0\t3\t22\t10.000000\t0.000000\t0.000000\t0.000000\t-35.361279\t149.164230\t30.000000\t1\n"
    )
    items = read_wpl(path)
    assert [(i.frame, i.command, i.x) for i in items] == [(5, 16, -353632620), (6, 22, -353612790)]


@pytest.mark.parametrize(
    ("text", "message"),
    [("QGC WPL 100\n", "first line"), ("QGC WPL 110\n0\t1\t3\t16\t0\t0\n", "12 tab-separated"),
     ("QGC WPL 110\n0\t1\t3\tX\t0\t0\t0\t0\t1\t2\t3\t1\n", "must be numbers"), ("QGC WPL 110\n", "no waypoints")],
)
def test_bad_wpl_files_name_the_line(tmp_path, text: str, message: str) -> None:
    path = tmp_path / "bad.waypoints"
    path.write_text(text)
    with pytest.raises(UserError, match=message):
        read_wpl(path)


@pytest.mark.parametrize(
    ("document", "message"),
    [
        ("{", "not a readable"),
        ('{"fileType": "Plan"}', "mission"),
        ('{"fileType": "Plan", "mission": {"items": []}}', "no items"),
        (
            '{"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "command": 16}]}}',
            "missing frame, params, autoContinue",
        ),
    ],
)
def test_bad_plan_files_are_user_errors(tmp_path, document: str, message: str) -> None:
    path = tmp_path / "bad.plan"
    path.write_text(document)
    with pytest.raises(UserError, match=message):
        read_plan(path)


def test_run_folder_files_and_headers(plan, tmp_path) -> None:
    written = write_plan_files(plan, tmp_path / "run")
    names = sorted(path.name for path in written)
    assert names == ["mission.plan", "mission.waypoints", "path.csv", "path_short.csv", "plan.json", "trajectory.csv"]
    trajectory = np.loadtxt(tmp_path / "run" / "trajectory.csv", delimiter=",", skiprows=1)
    assert (tmp_path / "run" / "trajectory.csv").read_text().splitlines()[0] == "t,x,y,z,vx,vy,vz,ax,ay,az"
    assert trajectory.shape[1] == 10 and np.diff(trajectory[:, 0]).max() <= 0.02 + 1e-6
    assert (tmp_path / "run" / "path.csv").read_text().splitlines()[0] == "x,y,z"
    np.testing.assert_allclose(
        np.loadtxt(tmp_path / "run" / "path_short.csv", delimiter=",", skiprows=1), plan.short_path_enu_m, atol=1e-6
    )
    stats = json.loads((tmp_path / "run" / "plan.json").read_text())
    for field in (
        "planner",
        "seed",
        "iterations",
        "nodes",
        "time_to_first_solution_s",
        "planning_time_s",
        "raw_length_m",
        "short_length_m",
        "trajectory_length_m",
        "duration_s",
        "max_speed_mps",
        "max_acceleration_mps2",
        "min_clearance_m",
        "home_enu_m",
    ):
        assert field in stats
    assert stats["max_speed_mps"] <= 2.0 and stats["max_acceleration_mps2"] <= 1.0 and stats["min_clearance_m"] > 0.5
    assert stats["planner"]["max_iterations"] == 500
