"""The sweep's plots as PNG canvases: success rate per setting (bars), and distributions (histograms)."""

from __future__ import annotations

import math

from sweep.png import Canvas, Rgb
from sweep.stats import Histogram, SettingSuccess

WIDTH_PX, HEIGHT_PX = 720, 420
BAR_ROW_PX = 22
_INK: Rgb = (30, 30, 30)
_GRID: Rgb = (215, 215, 215)
_BAR: Rgb = (66, 120, 190)
_REACHED: Rgb = (70, 160, 90)
_MISSED: Rgb = (210, 80, 70)
_LEFT_PX, _RIGHT_PX, _TOP_PX, _BOTTOM_PX = 70, 24, 48, 56


def success_chart(settings: list[SettingSuccess], title: str = "SUCCESS RATE") -> Canvas:
    """One horizontal bar per setting: the share of its flights that reached the goal."""
    label_px = min(360, max(6 * len(s.label) for s in settings) + 12) if settings else 60
    canvas = Canvas(WIDTH_PX, _TOP_PX + BAR_ROW_PX * max(1, len(settings)) + 24)
    canvas.text(WIDTH_PX // 2, 14, title, _INK, scale=2, align="centre")
    x0, x1 = label_px, WIDTH_PX - 110
    for tenth in range(0, 11, 5):
        x = x0 + (x1 - x0) * tenth // 10
        canvas.vline(x, _TOP_PX - 6, canvas.height_px - 20, _GRID)
        canvas.text(x, canvas.height_px - 16, f"{10 * tenth}%", _INK, align="centre")
    for i, setting in enumerate(settings):
        y = _TOP_PX + i * BAR_ROW_PX
        canvas.text(x0 - 8, y + 5, setting.label[: (label_px - 12) // 6], _INK, align="right")
        split = x0 + round((x1 - x0) * setting.rate)
        canvas.rect(x0, y, split, y + BAR_ROW_PX - 6, _REACHED)
        canvas.rect(split, y, x1, y + BAR_ROW_PX - 6, _MISSED)
        canvas.text(x1 + 8, y + 5, f"{100 * setting.rate:.0f}% ({setting.reached}/{setting.flights})", _INK)
    return canvas


def histogram_chart(hist: Histogram, title: str, unit: str) -> Canvas:
    """Bars of the flights' counts per bin, the bins' range below, the median and the count in the footer."""
    canvas = Canvas(WIDTH_PX, HEIGHT_PX)
    canvas.text(WIDTH_PX // 2, 14, title, _INK, scale=2, align="centre")
    x0, x1, y0, y1 = _LEFT_PX, WIDTH_PX - _RIGHT_PX, _TOP_PX, HEIGHT_PX - _BOTTOM_PX
    canvas.hline(x0, x1, y1, _INK)
    canvas.vline(x0, y0, y1, _INK)
    if not hist.values:
        canvas.text((x0 + x1) // 2, (y0 + y1) // 2, "NO FLIGHT MEASURED THIS", _INK, scale=2, align="centre")
        return canvas
    top = max(1, int(hist.counts.max()))
    for tick in sorted({top // 2, top} - {0}):
        y = y1 - round((y1 - y0) * tick / top)
        canvas.hline(x0 + 1, x1, y, _GRID)
        canvas.text(x0 - 6, y - 3, str(tick), _INK, align="right")
    canvas.text(x0 - 6, y1 - 3, "0", _INK, align="right")
    bins = len(hist.counts)
    for i, count in enumerate(hist.counts):
        left, right = x0 + (x1 - x0) * i // bins, x0 + (x1 - x0) * (i + 1) // bins
        canvas.rect(left + 1, y1 - round((y1 - y0) * int(count) / top), right - 1, y1, _BAR)
    for i in range(0, bins + 1, bins // 4 if bins >= 4 else 1):
        x = x0 + (x1 - x0) * i // bins
        canvas.vline(x, y1, y1 + 4, _INK)
        canvas.text(x, y1 + 8, _number(float(hist.edges[i])), _INK, align="centre")
    canvas.text(WIDTH_PX // 2, HEIGHT_PX - 22, f"{unit}; {hist.values} FLIGHTS, MEDIAN {_number(hist.median)}",
                _INK, align="centre")
    return canvas


def _number(value: float) -> str:
    return "-" if not math.isfinite(value) else f"{value:.3g}"
