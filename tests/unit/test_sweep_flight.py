"""One swept flight that cannot be planned is a row that says why, with every figure unmeasured."""

import dataclasses
import math

import pytest

from sweep.config import load_sweep
from sweep.flight import run_flight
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
