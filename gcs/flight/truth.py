"""The autopilot's own report of a run it flew (truth.csv, estimator.json in the run folder; see
autopilot/run_report.py): the true path and the estimator's error, which telemetry does not carry.

Only a spawned autopilot shares the run folder; for any other vehicle there is no report and
the summary measures from telemetry (the vehicle's estimate) instead.
"""

from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass

import numpy as np

from sim.frames import ned_to_enu

TRUTH_NAME, ESTIMATOR_NAME = "truth.csv", "estimator.json"


@dataclass(frozen=True, slots=True)
class VehicleTruth:
    times_us: np.ndarray
    pos_enu_m: np.ndarray
    """(N, 3) the true box centre, map ENU metres."""
    wind: dict[str, float]
    estimator_error_rms_m: float
    estimator_error_max_m: float


def load_truth(run_dir: pathlib.Path) -> VehicleTruth | None:
    """The report, or None when the autopilot wrote none (or an unreadable one)."""
    try:
        rows = np.loadtxt(run_dir / TRUTH_NAME, delimiter=",", skiprows=1, ndmin=2)
        report = json.loads((run_dir / ESTIMATOR_NAME).read_text())
        error = report["estimator_position_error_m"]
        wind = {str(k): float(v) for k, v in report["wind"].items()}
        rms, peak = float(error["rms"]), float(error["max"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if rows.shape[1] != 4:
        return None
    return VehicleTruth(rows[:, 0].astype(np.int64), np.asarray(ned_to_enu(rows[:, 1:4]), dtype=float), wind,
                        rms, peak)
