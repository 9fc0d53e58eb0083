"""One swept flight that cannot be planned is a row that says why, with every figure unmeasured."""

import dataclasses
import math

import pytest

from sweep.config import load_sweep
from sweep.flight import internal_errors, run_flight
from sweep.table import COLUMNS
from tests.conftest import PROJECT_ROOT

pytestmark = pytest.mark.unit

TINY = PROJECT_ROOT / "tests" / "fixtures" / "sweep" / "tiny.toml"


def test_a_flight_without_a_path_is_a_row_with_the_reason():
    # 1.2 m of margin leaves 10 cm between the hop map's inflated wall and ceiling: too narrow to find
    job = dataclasses.replace(load_sweep(TINY).jobs[0], margin_m=1.2, iterations=100)
    row = run_flight(job)
    assert set(row) == set(COLUMNS)
    assert row["reached_goal"] is False and row["margin_m"] == 1.2
    assert str(row["failure"]).startswith("no path from start to goal")
    assert all(math.isnan(row[c]) for c in ("tracking_rms_m", "min_clearance_m", "planning_time_s"))


def test_a_defect_in_one_flight_is_its_row_not_the_end_of_the_sweep(monkeypatch):
    def broken_planner(*args, **kwargs):
        raise ZeroDivisionError("a defect")

    monkeypatch.setattr("sweep.flight.plan_flight", broken_planner)
    jobs = load_sweep(TINY).jobs[:2]
    rows = [run_flight(job) for job in jobs]
    assert all(row["reached_goal"] is False for row in rows)
    assert str(rows[0]["failure"]).startswith("internal error: ZeroDivisionError: a defect (test_sweep_flight.py:")
    assert internal_errors(rows) == [job.index for job in jobs]
    assert internal_errors([dict(rows[0], failure="no path from start to goal")]) == []
