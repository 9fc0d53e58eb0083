"""The parsed map: boxes, blocks and the WorldMap, all in ENU metres, z up."""

from __future__ import annotations

import pathlib
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

SUPPORT_TOLERANCE_M = 1e-9
"""A top face this far above the query height still counts as under it (rounding)."""


def _frozen_vector(values) -> np.ndarray:
    array = np.array(values, dtype=np.float64).reshape(3)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, slots=True, eq=False)
class Box:
    """A closed axis-aligned box [min_m, max_m], ENU metres; the arrays are read-only (3,)."""

    min_m: np.ndarray
    max_m: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "min_m", _frozen_vector(self.min_m))
        object.__setattr__(self, "max_m", _frozen_vector(self.max_m))

    @property
    def size_m(self) -> np.ndarray:
        return self.max_m - self.min_m

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Box):
            return NotImplemented
        return bool(np.array_equal(self.min_m, other.min_m) and np.array_equal(self.max_m, other.max_m))

    __hash__ = None  # type: ignore[assignment]

    def describe(self) -> str:
        """'[x0, y0, z0]-[x1, y1, z1]' with compact numbers, for messages."""
        return f"[{_fmt(self.min_m)}]-[{_fmt(self.max_m)}]"


def _fmt(vector: np.ndarray) -> str:
    return ", ".join(f"{v:g}" for v in vector)


@dataclass(frozen=True, slots=True)
class Block:
    """An obstacle: its box, its colour (0-255 each) and the 1-based line of the map file that defines it."""

    box: Box
    rgb: tuple[int, int, int]
    line: int


@dataclass(frozen=True, slots=True, eq=False)
class WorldMap:
    """A parsed map file. start_enu_m / goal_enu_m come from `# start` / `# goal` comments, else None;
    `numbered` holds the several vehicles' `# start K x y z` / `# goal K x y z` lines, keyed (role, K)."""

    boundary: Box
    blocks: tuple[Block, ...]
    start_enu_m: np.ndarray | None = None
    goal_enu_m: np.ndarray | None = None
    path: pathlib.Path | None = None
    label: str | None = None
    """What messages call a map built in memory (default '<map>'); a file's map is called by its path."""
    numbered: Mapping[tuple[str, int], np.ndarray] = field(default_factory=dict)
    blocks_min_m: np.ndarray = field(init=False, repr=False)
    """(N, 3) raw block minima, read-only; row i belongs to blocks[i]."""
    blocks_max_m: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("start_enu_m", "goal_enu_m"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _frozen_vector(value))
        object.__setattr__(self, "numbered", {key: _frozen_vector(v) for key, v in self.numbered.items()})
        lows = np.array([b.box.min_m for b in self.blocks], dtype=np.float64).reshape(-1, 3)
        highs = np.array([b.box.max_m for b in self.blocks], dtype=np.float64).reshape(-1, 3)
        lows.setflags(write=False)
        highs.setflags(write=False)
        object.__setattr__(self, "blocks_min_m", lows)
        object.__setattr__(self, "blocks_max_m", highs)

    @property
    def name(self) -> str:
        """The file name for messages, else the label, else '<map>'."""
        if self.path is not None:
            return str(self.path)
        return self.label if self.label is not None else "<map>"

    @property
    def file_name(self) -> str:
        """The file's name without its folders (for short messages: STATUSTEXT), or '<map>'."""
        return self.path.name if self.path is not None else "<map>"

    def endpoint_enu_m(self, role: str) -> np.ndarray | None:
        """The map's `# start` (role "start") or `# goal` (role "goal") point, or None."""
        if role not in ("start", "goal"):
            raise ValueError(f"role must be 'start' or 'goal', got {role!r}")
        return self.start_enu_m if role == "start" else self.goal_enu_m

    def vehicle_endpoint_enu_m(self, role: str, index: int) -> np.ndarray | None:
        """Vehicle `index`'s (0-based) `# start K` / `# goal K` point; vehicle 0 falls back on the plain line."""
        point = self.numbered.get((role, index))
        if point is None and index == 0:
            return self.endpoint_enu_m(role)
        return point

    def has_numbered(self, role: str) -> bool:
        """Whether the map gives any vehicle its own `# start K` / `# goal K` line."""
        return any(r == role for r, _ in self.numbered)

    def support_height_m(
        self, x_m: float, y_m: float, z_m: float, half_x_m: float = 0.0, half_y_m: float = 0.0
    ) -> float:
        """Height (ENU z, m) of the surface a footprint at (x_m, y_m) would rest on from height z_m.

        The highest top face among blocks whose xy footprint overlaps (closed) the rectangle
        [x_m +- half_x_m] x [y_m +- half_y_m] and whose top is at or below z_m; the floor (the
        boundary's zmin) when no block qualifies.
        """
        lows, highs = self.blocks_min_m, self.blocks_max_m
        under = (
            (lows[:, 0] <= x_m + half_x_m)
            & (highs[:, 0] >= x_m - half_x_m)
            & (lows[:, 1] <= y_m + half_y_m)
            & (highs[:, 1] >= y_m - half_y_m)
            & (highs[:, 2] <= z_m + SUPPORT_TOLERANCE_M)
        )
        floor_m = float(self.boundary.min_m[2])
        if not under.any():
            return floor_m
        return max(floor_m, float(highs[under, 2].max()))
