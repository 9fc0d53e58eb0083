"""Plain-float 3-vectors: the tuple type every frame-tagged vector in treehop uses, and its arithmetic.

The controllers and the simulator step at 250 Hz to 1 kHz on three numbers at a time, where a
numpy array costs more to build than the arithmetic it does; these helpers keep that code
readable without it. Vectorised work over many points (the world, the planner) stays in numpy.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import SupportsFloat

Vec3 = tuple[float, float, float]

ZERO: Vec3 = (0.0, 0.0, 0.0)


def add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Vec3, b: Vec3) -> Vec3:
    """a - b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a: Vec3, k: float) -> Vec3:
    return (a[0] * k, a[1] * k, a[2] * k)


def dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a: Vec3) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def distance(a: Vec3, b: Vec3) -> float:
    return norm(sub(a, b))


def lerp(a: Vec3, b: Vec3, f: float) -> Vec3:
    """The point a fraction f of the way from a to b (f outside [0, 1] extrapolates)."""
    return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]))


def unit(a: Vec3, fallback: Vec3) -> Vec3:
    """a scaled to length 1, or `fallback` when a has no usable direction (zero or not finite)."""
    length = norm(a)
    if length <= 0.0 or not math.isfinite(length):
        return fallback
    return scale(a, 1.0 / length)


def minimum(a: Vec3, b: Vec3) -> Vec3:
    """The componentwise minimum (the low corner of the box spanned by a and b)."""
    return (min(a[0], b[0]), min(a[1], b[1]), min(a[2], b[2]))


def maximum(a: Vec3, b: Vec3) -> Vec3:
    """The componentwise maximum (the high corner of the box spanned by a and b)."""
    return (max(a[0], b[0]), max(a[1], b[1]), max(a[2], b[2]))


def as_vec3(values: Iterable[SupportsFloat]) -> Vec3:
    """Three floats from any three numbers (a list, a numpy array, a generator); ValueError for another count."""
    x, y, z = values
    return (float(x), float(y), float(z))
