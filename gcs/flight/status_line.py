"""The one live status line of a flight: progress, distance to the goal, speed, simulated time."""

import math
import sys
import time
from typing import TextIO

import numpy as np

from gcs.flight.vehicle_view import VehicleView
from sim import vec3

REFRESH_S = 0.25
PLAIN_REFRESH_S = 5.0  # when the output is not a terminal, a line every few seconds instead of redrawing


class StatusLine:
    """Redraws one line on a terminal; prints a line now and then elsewhere; events go on lines of their own."""

    def __init__(self, stream: TextIO = sys.stderr) -> None:
        self._stream = stream
        self._live = stream.isatty()
        self._last_s = -math.inf
        self._drawn = False

    def show(self, view: VehicleView, goal_enu_m: np.ndarray, progress: str) -> None:
        now_s = time.monotonic()
        if now_s - self._last_s < (REFRESH_S if self._live else PLAIN_REFRESH_S) or view.position is None:
            return
        self._last_s = now_s
        position = view.position
        distance_m = float(np.linalg.norm(np.asarray(position.pos_enu_m) - goal_enu_m))
        speed_mps = vec3.norm(position.vel_enu_mps)
        line = f"{progress:<22} goal {distance_m:6.2f} m   speed {speed_mps:4.2f} m/s   t {view.time_us * 1e-6:7.2f} s"
        if self._live:
            self._stream.write("\r" + line + "\x1b[K")
            self._drawn = True
        else:
            self._stream.write(line + "\n")
        self._stream.flush()

    def event(self, text: str) -> None:
        if self._drawn:
            self._stream.write("\r\x1b[K")
            self._drawn = False
        self._stream.write(text + "\n")
        self._stream.flush()
