"""Whole flights: `treehop-gcs fly --spawn-autopilot` on every map, as a mission and as an offboard stream.

Each flight runs both real processes over loopback UDP (missions at speed-up 20, offboard streams
at 3), then the run folder is read back: summary.json, both .rrd files (one recording,
overlapping sim_time), and flight.tlog.
"""

import json
import pathlib
import subprocess

import numpy as np
import pytest
from pymavlink import mavutil

from tests.conftest import PROJECT_ROOT, shared_maps, shipped_maps
from tests.flight_process import FLIGHT_ENV, fly_argv
from tests.rrd_reader import entity_paths, recording_ids, timeline_range_ns

pytestmark = pytest.mark.sitl

MARGIN_M = 0.5
FLIGHT_TIMEOUT_S = 240
MISSION_SPEEDUP = 20
OFFBOARD_SPEEDUP = 3
# The course's maps carry no start/goal lines. map1 has none at all: a pair students used, across the
# window wall. map4's are the starter code's defaults.
SHARED_MAP_ENDPOINTS = {
    "map1": ["--start", "5.0,17.0,3.0", "--goal", "3.954360487979886,-3.822833826909669,4.058209137433761"],
    "map4": ["--start", "7.954360487979886,6.822833826909669,1.058209137433761",
             "--goal", "44.304797815557095,29.328280798754054,4.454834705539382"],
}


def flight_cases() -> list[tuple[pathlib.Path, list[str]]]:
    cases = [(path, []) for path in shipped_maps()]
    cases += [(path, SHARED_MAP_ENDPOINTS.get(path.stem, [])) for path in shared_maps()]
    return cases


def fly(
    map_path: pathlib.Path, mode: str, instance: int, run_dir: pathlib.Path, *extra: str
) -> subprocess.CompletedProcess:
    # An offboard stream may pause at most COM_OF_LOSS_T (1 s) of simulated time, and while it pauses the
    # vehicle flies on the last setpoint's feed-forward (as PX4 does): at 2 m/s, 0.4 m off the path in half a
    # second. This machine kind stalls a process for 150 ms of wall time now and then, and CI's two busy cores
    # longer: at 5x a forest flight there hit a tree. So offboard streams fly at 3x; missions, which fly on the
    # vehicle, at 20x.
    speedup = MISSION_SPEEDUP if mode == "mission" else OFFBOARD_SPEEDUP
    return subprocess.run(fly_argv(map_path, run_dir, instance, "--seed", "1", *extra, mode=mode, speedup=speedup),
                          cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=FLIGHT_TIMEOUT_S, env=FLIGHT_ENV)


def tlog_path_length_m(tlog: pathlib.Path) -> tuple[int, float]:
    log = mavutil.mavlink_connection(str(tlog))
    points, last_time = [], -1
    while (msg := log.recv_match(type="LOCAL_POSITION_NED")) is not None:
        if msg.time_boot_ms > last_time:  # each report once, though both links carried it
            points.append((msg.x, msg.y, msg.z))
            last_time = msg.time_boot_ms
    flown = np.array(points)
    return len(points), float(np.linalg.norm(np.diff(flown, axis=0), axis=1).sum())


CASES = [(path, extra, mode) for path, extra in flight_cases() for mode in ("mission", "offboard")]
FIRST_INSTANCE = 40


@pytest.mark.parametrize(("map_path", "extra", "mode", "instance"),
                         [pytest.param(*case, FIRST_INSTANCE + i, marks=pytest.mark.instances(FIRST_INSTANCE + i),
                                       id=f"{case[0].parent.name}-{case[0].stem}-{case[2]}")
                          for i, case in enumerate(CASES)])
def test_fly_reaches_the_goal_without_collision(map_path: pathlib.Path, extra: list[str], mode: str, instance: int,
                                                tmp_path: pathlib.Path) -> None:
    result = fly(map_path, mode, instance, tmp_path, *extra)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached_goal"] and summary["collisions"] == 0
    assert summary["tracking_max_m"] < MARGIN_M, summary
    assert summary["min_clearance_m"] > 0.0

    gcs_rrd, autopilot_rrd = tmp_path / "gcs.rrd", tmp_path / "autopilot.rrd"
    assert recording_ids(gcs_rrd) == recording_ids(autopilot_rrd) and len(recording_ids(gcs_rrd)) == 1
    gcs_entities, autopilot_entities = entity_paths(gcs_rrd), entity_paths(autopilot_rrd)
    assert "/gcs/tracking_error_m" in gcs_entities and any(p.startswith("/world/map") for p in gcs_entities)
    assert "/world/vehicle" in autopilot_entities
    gcs_lo, gcs_hi = timeline_range_ns(gcs_rrd)
    autopilot_lo, autopilot_hi = timeline_range_ns(autopilot_rrd)
    assert gcs_lo < autopilot_hi and autopilot_lo < gcs_hi, "the two files' sim_time ranges do not overlap"

    # summary.json measures the autopilot's true path (truth.csv); the tlog carries the estimate, which
    # is the same path plus the estimator's jitter, so never much shorter.
    assert summary["figures_from"] == "truth"
    truth = np.loadtxt(tmp_path / "truth.csv", delimiter=",", skiprows=1)
    truth_length_m = float(np.linalg.norm(np.diff(truth[:, 1:4], axis=0), axis=1).sum())
    assert truth_length_m == pytest.approx(summary["flown_length_m"], rel=1e-9)
    reports, tlog_length_m = tlog_path_length_m(tmp_path / "flight.tlog")
    assert reports > 100
    assert tlog_length_m > 0.95 * truth_length_m
