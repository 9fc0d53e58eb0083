"""The results table: one row per flight, the flight's settings, every field of its summary.json
(as `treehop-gcs fly` writes it) and its plan's figures; written as CSV in flight order.

Columns measured on the wall clock (WALL_CLOCK_COLUMNS) differ from machine to machine and run to
run; every other column is fixed by the config and the seeds.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import pathlib

from gcs.flight.summary import FlightSummary
from sweep.job import FlightJob

Row = dict[str, object]

JOB_COLUMNS = ("flight", "map", "seed", "mode", "vmax_mps", "amax_mps2", "margin_m", "planner", "iterations",
               "wind_speed_mps", "wind_from_deg", "wind_turbulence_mps")
_SUMMARY_FROM_JOB = ("map", "seed", "mode", "wind")
SUMMARY_COLUMNS = tuple(f.name for f in dataclasses.fields(FlightSummary) if f.name not in _SUMMARY_FROM_JOB)
_PLAN_STATS = ("planning_time_s", "iterations", "nodes", "trajectory_length_m", "duration_s", "min_clearance_m")
PLAN_COLUMNS = tuple(f"plan_{name}" if not name.startswith("planning") else name for name in _PLAN_STATS)
COLUMNS = JOB_COLUMNS + SUMMARY_COLUMNS + PLAN_COLUMNS + ("failure",)
WALL_CLOCK_COLUMNS = ("wall_time_s", "achieved_speedup", "planning_time_s")


def job_columns(job: FlightJob) -> Row:
    return {"flight": job.index, "map": job.map_label, "seed": job.seed, "mode": job.mode, "vmax_mps": job.vmax_mps,
            "amax_mps2": job.amax_mps2, "margin_m": job.margin_m, "planner": job.planner,
            "iterations": job.iterations, "wind_speed_mps": job.wind.speed_mps, "wind_from_deg": job.wind.from_deg,
            "wind_turbulence_mps": job.wind.turbulence_mps}


def flight_row(job: FlightJob, summary: dict[str, object], plan_stats: dict[str, object], failure: str) -> Row:
    row = job_columns(job)
    row.update({name: summary[name] for name in SUMMARY_COLUMNS})
    row.update({column: plan_stats[name] for column, name in zip(PLAN_COLUMNS, _PLAN_STATS, strict=True)})
    row["failure"] = failure
    return row


def failed_row(job: FlightJob, failure: str) -> Row:
    """A flight that never got a plan: not reached, every figure unmeasured."""
    row: Row = dict.fromkeys(COLUMNS, math.nan)
    row.update(job_columns(job))
    row.update({"reached_goal": False, "interrupted": False, "collisions": 0, "failure": failure})
    return row


def cell(value: object) -> str:
    """CSV text: floats exactly (repr), an unmeasured figure (NaN, inf, None) empty, a point as 'x y z'."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return " ".join(cell(v) for v in value)
    return str(value)


def write_csv(rows: list[Row], path: pathlib.Path) -> None:
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        writer.writerows([cell(row[name]) for name in COLUMNS] for row in rows)


def read_csv(path: pathlib.Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def numbers(rows: list[Row], column: str) -> list[float]:
    """The column's measured values (finite numbers) across the rows."""
    out = []
    for row in rows:
        value = row[column]
        if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
            out.append(float(value))
    return out
