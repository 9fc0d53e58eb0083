"""The sweep's Rerun recording (sweep.rrd): each flight's figures on the `flight` timeline, the success
rates and the distributions as bar charts, and the PNG plots themselves as images.

    sweep/flights/<column>       Scalars, one row per flight (sequence timeline `flight`), where measured
    sweep/success_rate           BarChart, percent per setting, in the order of sweep/settings
    sweep/settings               TextDocument (markdown): the settings, their flights and rates
    sweep/histograms/<column>    BarChart of flight counts, abscissa the bins' centres, widths the bins'
    sweep/plots/<name>           EncodedImage: the PNG written beside the table
"""

from __future__ import annotations

import math
import pathlib
import uuid

import numpy as np
import rerun as rr

from sweep.stats import Histogram, SettingSuccess
from sweep.table import Row

APPLICATION_ID = "treehop"
TIMELINE = "flight"
FLIGHT_COLUMNS = ("reached_goal", "tracking_rms_m", "tracking_max_m", "min_clearance_m", "planning_time_s",
                  "estimator_error_rms_m", "flight_time_s")


def write_recording(path: pathlib.Path, rows: list[Row], settings: list[SettingSuccess],
                    histograms: list[Histogram], plots: dict[str, bytes]) -> None:
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=str(uuid.uuid4()))
    rec.save(str(path))
    for column in FLIGHT_COLUMNS:
        flights, values = _column(rows, column)
        if len(flights):
            rec.send_columns(f"sweep/flights/{column}", indexes=[rr.TimeColumn(TIMELINE, sequence=flights)],
                             columns=rr.Scalars.columns(scalars=values))
    rec.log("sweep/success_rate", rr.BarChart(np.array([100.0 * s.rate for s in settings])), static=True)
    lines = ["| # | setting | reached | flights | rate |", "|---|---|---|---|---|"]
    lines += [f"| {i} | {s.label} | {s.reached} | {s.flights} | {100 * s.rate:.0f}% |" for i, s in enumerate(settings)]
    rec.log("sweep/settings", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True)
    for hist in histograms:
        if hist.values:
            rec.log(f"sweep/histograms/{hist.column}",
                    rr.BarChart(hist.counts.astype(np.float64), abscissa=0.5 * (hist.edges[:-1] + hist.edges[1:]),
                                widths=np.diff(hist.edges)), static=True)
    for name, png in plots.items():
        rec.log(f"sweep/plots/{name}", rr.EncodedImage(contents=png, media_type="image/png"), static=True)
    rec.flush()
    rec.disconnect()


def _column(rows: list[Row], column: str) -> tuple[np.ndarray, np.ndarray]:
    """(flight numbers, values) of the flights that measured `column` (a bool counts 0 or 1)."""
    flights, values = [], []
    for row in rows:
        value, flight = row[column], row["flight"]
        if isinstance(value, int | float) and isinstance(flight, int) and math.isfinite(value):
            flights.append(flight)
            values.append(float(value))
    return np.array(flights, dtype=np.int64), np.array(values, dtype=np.float64)
