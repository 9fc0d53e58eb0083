"""What the sweep's plots show, computed once for the PNGs and the Rerun recording (pure)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sweep.table import JOB_COLUMNS, Row, numbers

HISTOGRAM_BINS = 20
_NOT_SETTINGS = ("flight", "seed")  # a setting's flights differ only in these


@dataclass(frozen=True, slots=True)
class SettingSuccess:
    label: str  # the varied settings' values, e.g. "window.txt offboard vmax 2"
    reached: int
    flights: int

    @property
    def rate(self) -> float:
        return self.reached / self.flights


@dataclass(frozen=True, slots=True)
class Histogram:
    column: str
    edges: np.ndarray  # (bins + 1,)
    counts: np.ndarray  # (bins,)
    values: int  # the measured values counted (a flight with no figure is not)
    median: float


def varied_settings(rows: list[Row]) -> list[str]:
    """The job columns (but flight and seed) that take more than one value in the sweep."""
    return [c for c in JOB_COLUMNS if c not in _NOT_SETTINGS and len({str(row[c]) for row in rows}) > 1]


def success_by_setting(rows: list[Row]) -> list[SettingSuccess]:
    """The share of flights that reached the goal, per combination of the varied settings (in flight order)."""
    varied = varied_settings(rows)
    tallies: dict[str, list[int]] = {}
    for row in rows:
        label = " ".join(_setting_text(c, row[c]) for c in varied) or "all flights"
        tally = tallies.setdefault(label, [0, 0])
        tally[0] += bool(row["reached_goal"])
        tally[1] += 1
    return [SettingSuccess(label, reached, flights) for label, (reached, flights) in tallies.items()]


def histogram(rows: list[Row], column: str, bins: int = HISTOGRAM_BINS) -> Histogram:
    values = np.asarray(numbers(rows, column), dtype=float)
    if not len(values):
        return Histogram(column, np.zeros(0), np.zeros(0, dtype=np.int64), 0, float("nan"))
    lo, hi = float(values.min()), float(values.max())
    if hi <= lo:
        lo, hi = lo - 0.5 * max(abs(lo), 1e-3), hi + 0.5 * max(abs(hi), 1e-3)
    counts, edges = np.histogram(values, bins=bins, range=(lo, hi))
    return Histogram(column, edges, counts, len(values), float(np.median(values)))


def _setting_text(column: str, value: object) -> str:
    if column == "map":
        return str(value).rsplit("/", 1)[-1]
    if column in ("mode", "planner"):
        return str(value)
    short = {"vmax_mps": "vmax", "amax_mps2": "amax", "margin_m": "margin", "iterations": "iter",
             "wind_speed_mps": "wind", "wind_from_deg": "from", "wind_turbulence_mps": "turb"}[column]
    return f"{short} {value:g}" if isinstance(value, float) else f"{short} {value}"
