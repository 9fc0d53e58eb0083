"""What only the autopilot knows about a run, written into its run folder at exit.

Telemetry carries the estimate, never the truth, so a ground station cannot measure from it how
closely the vehicle really flew or how wrong its estimator was. With --run-dir the autopilot
writes both:

  truth.csv        time_us,north_m,east_m,down_m: the true position (box centre, NED about the map
                   origin) every TRUTH_INTERVAL_US of simulated time
  estimator.json   {"seed", "wind": {speed_mps, from_deg, turbulence_mps} as flown at exit,
                    "estimator_position_error_m": {"rms", "max", "samples"}}

`treehop-gcs fly --spawn-autopilot` reads them for summary.json (gcs/flight/truth.py).
"""

from __future__ import annotations

import json
from pathlib import Path

from autopilot.state_estimation import StateEstimation

TRUTH_NAME, ESTIMATOR_NAME = "truth.csv", "estimator.json"
TRUTH_INTERVAL_US = 20_000


class RunReport:
    def __init__(self, run_dir: Path, seed: int) -> None:
        self._run_dir = run_dir
        self._seed = seed
        self._rows: list[str] = []
        self._next_us = 0

    def record(self, time_us: int, pos_ned_m: tuple[float, float, float]) -> None:
        """Called every physics step; keeps a row every TRUTH_INTERVAL_US."""
        if time_us < self._next_us:
            return
        self._next_us = time_us + TRUTH_INTERVAL_US
        n, e, d = pos_ned_m
        self._rows.append(f"{time_us},{n!r},{e!r},{d!r}\n")

    def write(self, estimation: StateEstimation) -> None:
        with (self._run_dir / TRUTH_NAME).open("w") as f:
            f.write("time_us,north_m,east_m,down_m\n")
            f.writelines(self._rows)
        error = estimation.position_error
        report = {"seed": self._seed, "wind": estimation.wind_setting.as_dict(),
                  "estimator_position_error_m": {"rms": error.rms_m, "max": error.max_m, "samples": error.samples}}
        (self._run_dir / ESTIMATOR_NAME).write_text(json.dumps(report, indent=2) + "\n")
