"""The sweep's output folder: results.csv, the PNG plots and sweep.rrd, and the lines printed at the end."""

from __future__ import annotations

import pathlib

from sweep.plots import histogram_chart, success_chart
from sweep.recording import write_recording
from sweep.stats import histogram, success_by_setting
from sweep.table import Row, write_csv

RESULTS_NAME, RECORDING_NAME = "results.csv", "sweep.rrd"
# (file stem, column, title, unit)
DISTRIBUTIONS = (
    ("tracking_error", "tracking_rms_m", "TRACKING ERROR (RMS)", "METRES"),
    ("clearance", "min_clearance_m", "CLOSEST APPROACH TO AN OBSTACLE", "METRES"),
    ("planning_time", "planning_time_s", "PLANNING TIME", "SECONDS"),
)


def write_report(rows: list[Row], out_dir: pathlib.Path) -> list[str]:
    """Everything into `out_dir`; returns the lines that tell the user what came out."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out_dir / RESULTS_NAME)
    settings = success_by_setting(rows)
    histograms = [histogram(rows, column) for _, column, _, _ in DISTRIBUTIONS]
    plots = {"success_rate": success_chart(settings).png()}
    for (stem, _, title, unit), hist in zip(DISTRIBUTIONS, histograms, strict=True):
        plots[stem] = histogram_chart(hist, title, unit).png()
    for stem, png in plots.items():
        (out_dir / f"{stem}.png").write_bytes(png)
    write_recording(out_dir / RECORDING_NAME, rows, settings, histograms, plots)
    lines = [f"  {s.label}: {s.reached}/{s.flights} reached the goal ({100 * s.rate:.0f}%)" for s in settings]
    medians = ", ".join(f"{column} {hist.median:.3g}" for (_, column, _, _), hist in zip(DISTRIBUTIONS, histograms,
                                                                                          strict=True))
    pngs = ", ".join(f"{stem}.png" for stem in plots)
    return [*lines, f"  medians: {medians}", f"results: {out_dir / RESULTS_NAME}",
            f"plots: {pngs}; open the recording: rerun {out_dir / RECORDING_NAME}"]
