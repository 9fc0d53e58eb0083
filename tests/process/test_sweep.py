"""`treehop-gcs sweep` as a user runs it (its own process, two local workers) on a tiny sweep, and the same
sweep on a local Dask cluster (two worker processes on loopback): the same table, but for the wall clock."""

import math
import subprocess
import sys

import distributed  # the test extra installs it (for users, --cluster is the optional extra treehop[cluster])
import pytest

from sim.errors import UserError
from sweep.config import load_sweep
from sweep.runner import run_cluster
from sweep.table import COLUMNS, WALL_CLOCK_COLUMNS, cell, read_csv
from tests.conftest import PROJECT_ROOT
from tests.png_reader import read_png
from tests.rrd_reader import entity_paths, read_component

# One worker takes the module, so that its sweep (four flights, two worker processes) runs once, not once a worker.
pytestmark = [pytest.mark.process, pytest.mark.xdist_group("sweep-module")]

TINY = PROJECT_ROOT / "tests" / "fixtures" / "sweep" / "tiny.toml"
PLOTS = ("success_rate", "tracking_error", "clearance", "planning_time")


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "out"
    result = subprocess.run([sys.executable, "-m", "sweep", "sweep", str(TINY), "--workers", "2", "--out", str(out)],
                            cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, result.stderr
    return out, result


def test_the_table_has_a_row_per_flight_with_the_summary_fields(local_run):
    out, result = local_run
    rows = read_csv(out / "results.csv")
    assert list(rows[0]) == list(COLUMNS)
    assert [row["flight"] for row in rows] == ["0", "1", "2", "3"]
    assert [(row["seed"], row["mode"]) for row in rows] == [("0", "mission"), ("0", "offboard"), ("1", "mission"),
                                                            ("1", "offboard")]
    for row in rows:
        assert row["reached_goal"] == "True" and row["failure"] == "" and row["collisions"] == "0"
        assert row["figures_from"] == "truth" and row["wind_speed_mps"] == "2.0"
        assert 0.0 < float(row["tracking_rms_m"]) < 0.3 and float(row["min_clearance_m"]) > 0.3
        assert 0.0 < float(row["estimator_error_rms_m"]) < 0.5 and float(row["planning_time_s"]) > 0.0
        assert float(row["flight_time_s"]) > float(row["plan_duration_s"])  # take-off and landing besides
    # gusts and sensor noise follow the seed: the two seeds fly differently
    assert rows[0]["estimator_error_rms_m"] != rows[2]["estimator_error_rms_m"]
    assert "sweep: 4/4 flights (100%), 4 reached the goal" in result.stderr and "flights/min" in result.stderr
    lines = result.stdout.splitlines()
    assert {"  mission: 2/2 reached the goal (100%)", "  offboard: 2/2 reached the goal (100%)"} <= set(lines)


def test_the_plots_are_pngs_and_in_the_recording(local_run):
    out, _ = local_run
    for name in PLOTS:
        assert read_png(out / f"{name}.png").shape[1] == 720
    rrd = out / "sweep.rrd"
    assert {f"/sweep/plots/{name}" for name in PLOTS} | {"/sweep/success_rate", "/sweep/histograms/tracking_rms_m",
                                                         "/sweep/flights/tracking_rms_m"} <= entity_paths(rrd)
    flights, values = read_component(rrd, "/sweep/flights/tracking_rms_m", "Scalars:scalars", "flight")
    table = [float(row["tracking_rms_m"]) for row in read_csv(out / "results.csv")]
    assert flights.tolist() == [0, 1, 2, 3] and [v[0] for v in values] == table
    ((image,),) = read_component(rrd, "/sweep/plots/clearance", "EncodedImage:blob")[1]
    assert bytes(image) == (out / "clearance.png").read_bytes()
    ((rates,),) = read_component(rrd, "/sweep/success_rate", "BarChart:values")[1]
    assert rates["buffer"] == [100.0, 100.0]  # mission and offboard, each 2 of 2


def test_a_dask_cluster_gives_the_same_table(local_run):
    out, _ = local_run
    jobs = load_sweep(TINY).jobs
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        rows = run_cluster(cluster.scheduler_address, jobs, lambda row: None)
    local = read_csv(out / "results.csv")
    compared = [c for c in COLUMNS if c not in WALL_CLOCK_COLUMNS]
    assert [{c: cell(row[c]) for c in compared} for row in rows] == [{c: row[c] for c in compared} for row in local]
    assert all(math.isfinite(float(row["wall_time_s"])) for row in rows)


def test_a_cluster_address_that_is_not_one_is_a_user_error():
    with pytest.raises(UserError, match="^--cluster nonsense: cannot reach a Dask scheduler there"):
        run_cluster("nonsense", load_sweep(TINY).jobs, lambda row: None)
