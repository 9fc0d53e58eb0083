"""Gaussian noise for the sensors and the wind (pure): unit normals drawn from the injected Generator in blocks.

One numpy call per block instead of per sample (a call costs about a microsecond, and the IMU
samples at the physics rate), and the rows come out of a C-level iterator, so taking one
(`next(rows)`) costs no Python call; the same seed and the same sequence of draws give the
same numbers.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np

BLOCK_ROWS = 512


def normal_rows(rng: np.random.Generator, width: int, block_rows: int = BLOCK_ROWS) -> Iterator[list[float]]:
    """Endless rows of `width` unit normal floats; a block of `block_rows` is drawn when the last one runs out."""
    blocks = iter(lambda: rng.standard_normal((block_rows, width)).tolist(), None)
    return itertools.chain.from_iterable(blocks)
