"""Gaussian noise for the sensors: unit normals drawn from the injected Generator in blocks.

One numpy call per block instead of per sample (a call costs about a microsecond, and the IMU
samples at the physics rate); the same seed and the same sequence of draws give the same
numbers.
"""

from __future__ import annotations

import numpy as np

_BLOCK_ROWS = 512


class NormalStream:
    """Rows of `width` unit normal floats."""

    def __init__(self, rng: np.random.Generator, width: int) -> None:
        self._rng = rng
        self._width = width
        self._rows: list[list[float]] = []
        self._next = 0

    def row(self) -> list[float]:
        if self._next == len(self._rows):
            self._rows = self._rng.standard_normal((_BLOCK_ROWS, self._width)).tolist()
            self._next = 0
        row = self._rows[self._next]
        self._next += 1
        return row
