"""`treehop-gcs fly --vehicles 2 --spawn-autopilot` on maps/fleet/crossing.txt: two vehicles whose plans cross in the
middle, flown at once on one autopilot process (instances 172 and 173), reach their goals with no contact; the
second is delayed because flown together the plans would meet, and one recording holds both."""

import json
import subprocess

import numpy as np
import pytest

from gcs.fleet.deconflict import TimedTrajectory, closest_approach_m
from gcs.trajectory.types import Trajectory
from sim.quadrotor import DEFAULT_PRESET, load_vehicle
from sim.quadrotor.fleet_contact import touching_pairs
from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR
from tests.flight_process import FLIGHT_ENV, fly_argv
from tests.rrd_reader import entity_paths, recording_ids
from tests.udp_ports import claim_instance

FIRST = 172
pytestmark = [pytest.mark.sitl, pytest.mark.instances(FIRST, FIRST + 1)]
SPEEDUP = 3  # offboard streams in the suite fly at 3x (tests/sitl/test_fly.py says why)
MARGIN_M = 0.5


def planned(path) -> Trajectory:
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    return Trajectory(rows[:, 0], rows[:, 1:4], rows[:, 4:7], rows[:, 7:10])


def test_two_vehicles_crossing_paths_reach_their_goals_without_contact(tmp_path):
    claim_instance(FIRST + 1)
    done = subprocess.run(fly_argv(SHIPPED_MAPS_DIR / "fleet" / "crossing.txt", tmp_path, FIRST, "--vehicles", "2",
                                   speedup=SPEEDUP, mode="offboard"),
                          cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=180, env=FLIGHT_ENV)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    summaries = [json.loads((tmp_path / f"summary-{k}.json").read_text()) for k in range(2)]
    for k, summary in enumerate(summaries):
        assert summary["reached_goal"] and summary["collisions"] == 0, summary
        assert summary["fleet"] == {"vehicle": k, "instance": FIRST + k, "start_delay_s": summary["fleet"]
                                    ["start_delay_s"], "failure": None}
        assert not any(event["text"].startswith("Crash") for event in summary["events"])
    assert summaries[0]["fleet"]["start_delay_s"] == 0.0

    # flown together the two plans would meet; the delay keeps them apart by the boxes and the margin
    half = load_vehicle(DEFAULT_PRESET).box_half_extents_m
    separation_m = 2.0 * float(np.linalg.norm(half)) + MARGIN_M
    first, second = (planned(tmp_path / f"vehicle-{k}" / "trajectory.csv") for k in range(2))
    delay_s = summaries[1]["fleet"]["start_delay_s"]
    assert closest_approach_m(TimedTrajectory(first, 0.0), TimedTrajectory(second, 0.0), 0.0) < separation_m
    assert closest_approach_m(TimedTrajectory(first, 0.0), TimedTrajectory(second, delay_s)) >= separation_m

    # the true paths, on the one clock: never in contact
    truths = [np.loadtxt(tmp_path / f"instance-{FIRST + k}" / "truth.csv", delimiter=",", skiprows=1)
              for k in range(2)]
    rows = min(len(t) for t in truths)
    np.testing.assert_array_equal(truths[0][:rows, 0], truths[1][:rows, 0])
    assert not any(touching_pairs([tuple(truths[0][i, 1:]), tuple(truths[1][i, 1:])], [half, half])
                   for i in range(rows))
    assert np.linalg.norm(truths[0][:rows, 1:] - truths[1][:rows, 1:], axis=1).min() > separation_m - MARGIN_M

    # one recording: the ground station's plans and each instance's vehicle
    rrds = [tmp_path / "gcs.rrd", *(tmp_path / f"instance-{FIRST + k}" / "autopilot.rrd" for k in range(2))]
    assert len(set().union(*(recording_ids(rrd) for rrd in rrds))) == 1
    assert {"/world/plan-0/trajectory", "/world/plan-1/trajectory"} <= entity_paths(rrds[0])
    for k in range(2):
        assert f"/world/vehicle-{FIRST + k}" in entity_paths(rrds[1 + k])
