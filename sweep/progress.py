"""The sweep's progress line: flights done, how many reached the goal, the rate and the time left."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import TextIO

PLAIN_REFRESH_S = 5.0  # when the output is not a terminal, a line now and then instead of redrawing one


def progress_text(done: int, total: int, reached: int, elapsed_s: float) -> str:
    """`12/48 flights (25%), 11 reached the goal, 21.3 flights/min, about 1:41 left`."""
    share = 100.0 * done / total if total else 100.0
    text = f"{done}/{total} flights ({share:.0f}%), {reached} reached the goal"
    if done == 0 or elapsed_s <= 0.0:
        return text
    rate_per_s = done / elapsed_s
    return f"{text}, {60.0 * rate_per_s:.1f} flights/min, about {clock_text((total - done) / rate_per_s)} left"


def clock_text(seconds: float) -> str:
    """H:MM:SS or M:SS, rounded up to the second."""
    whole = max(0, math.ceil(seconds))
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class Progress:
    """Redraws the line on a terminal after each flight; elsewhere prints it every PLAIN_REFRESH_S and at the end."""

    def __init__(self, total: int, stream: TextIO = sys.stderr, clock: Callable[[], float] = time.monotonic) -> None:
        self.total = total
        self.done = 0
        self.reached = 0
        self._stream = stream
        self._clock = clock
        self._live = stream.isatty()
        self._began_s = clock()
        self._shown_s = -math.inf

    @property
    def elapsed_s(self) -> float:
        return self._clock() - self._began_s

    def flight_done(self, reached_goal: bool) -> None:
        self.done += 1
        self.reached += bool(reached_goal)
        now_s = self._clock()
        last = self.done == self.total
        if not (self._live or last or now_s - self._shown_s >= PLAIN_REFRESH_S):
            return
        self._shown_s = now_s
        text = "sweep: " + progress_text(self.done, self.total, self.reached, now_s - self._began_s)
        if self._live:
            self._stream.write("\r\x1b[2K" + text + ("\n" if last else ""))
        else:
            self._stream.write(text + "\n")
        self._stream.flush()
