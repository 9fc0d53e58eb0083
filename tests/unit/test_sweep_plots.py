"""The sweep's PNGs (our own writer, read back), its charts' content and its progress line."""

import io

import numpy as np
import pytest

from sweep.plots import histogram_chart, success_chart
from sweep.png import Canvas, png_bytes
from sweep.progress import Progress, clock_text, progress_text
from sweep.stats import SettingSuccess, histogram, success_by_setting
from tests.png_reader import read_png

pytestmark = pytest.mark.unit


def test_a_png_reads_back_pixel_for_pixel():
    pixels = np.random.default_rng(1).integers(0, 256, size=(7, 11, 3), dtype=np.uint8)
    assert np.array_equal(read_png(png_bytes(pixels)), pixels)


def test_text_is_drawn_in_the_ink_and_clipped_at_the_edges():
    canvas = Canvas(40, 12)
    canvas.text(1, 1, "A1", (255, 0, 0))
    red = np.all(canvas.pixels == (255, 0, 0), axis=2)
    assert red[:, :6].sum() == 18 and red[:, 7:12].sum() == 10  # the glyphs' lit pixels: A has 18, 1 has 10
    canvas.text(36, 8, "WW", (0, 0, 255), scale=3)  # far off the canvas: clipped, no error
    assert canvas.pixels.shape == (12, 40, 3)


def rows_of(values, column="tracking_rms_m"):
    return [{"flight": i, column: v, "reached_goal": v < 0.1, "map": "a.txt", "seed": i, "mode": "mission"}
            for i, v in enumerate(values)]


def test_the_histogram_counts_every_measured_flight_and_draws_its_bars():
    rows = rows_of([0.05, 0.07, float("nan"), 0.2, 0.21])
    hist = histogram(rows, "tracking_rms_m", bins=4)
    assert hist.values == 4 and hist.counts.tolist() == [2, 0, 0, 2] and hist.median == pytest.approx(0.135)
    image = read_png(histogram_chart(hist, "TRACKING", "METRES").png())
    bar = np.all(image == (66, 120, 190), axis=2)
    columns = np.flatnonzero(bar.any(axis=0))
    assert columns.min() < image.shape[1] // 3 and columns.max() > 2 * image.shape[1] // 3  # the two end bins
    assert not bar[:, image.shape[1] // 2].any()  # and nothing between


def test_a_histogram_of_nothing_says_so():
    hist = histogram(rows_of([float("nan")]), "tracking_rms_m")
    assert hist.values == 0
    assert read_png(histogram_chart(hist, "T", "M").png()).shape == (420, 720, 3)


def test_success_per_setting_groups_the_seeds():
    rows = [{"flight": i, "map": "a.txt", "seed": i // 2, "mode": ("mission", "offboard")[i % 2],
             "reached_goal": i != 2} for i in range(6)]
    for column in ("vmax_mps", "amax_mps2", "margin_m", "planner", "iterations", "wind_speed_mps", "wind_from_deg",
                   "wind_turbulence_mps"):
        for row in rows:
            row[column] = 1.0
    assert success_by_setting(rows) == [SettingSuccess("mission", 2, 3), SettingSuccess("offboard", 3, 3)]
    image = read_png(success_chart(success_by_setting(rows)).png())
    green, red = (np.all(image == c, axis=2).sum() for c in ((70, 160, 90), (210, 80, 70)))
    assert green > 0 and red > 0 and green == pytest.approx(5 * red, rel=0.05)  # 5 of 6 reached


def test_the_progress_line_gives_the_rate_and_the_time_left():
    assert progress_text(12, 48, 11, 36.0) == \
        "12/48 flights (25%), 11 reached the goal, 20.0 flights/min, about 1:48 left"
    assert progress_text(0, 4, 0, 0.0) == "0/4 flights (0%), 0 reached the goal"
    assert clock_text(3725.2) == "1:02:06"
    now = [0.0]
    out = io.StringIO()
    progress = Progress(3, out, clock=lambda: now[0])
    for t_s, reached in ((1.0, True), (2.0, False), (9.0, True)):
        now[0] = t_s
        progress.flight_done(reached)
    # not a terminal: the first line, then one every PLAIN_REFRESH_S, and the last
    assert out.getvalue().splitlines() == [
        "sweep: 1/3 flights (33%), 1 reached the goal, 60.0 flights/min, about 0:02 left",
        "sweep: 3/3 flights (100%), 2 reached the goal, 20.0 flights/min, about 0:00 left"]
