"""A quintic interpolating B-spline through waypoints, with an arc-length table for reparameterisation.

The curve parameter u is the chord length along the waypoints (metres), and each end leaves along its
first or last waypoint segment with zero second derivative, so two waypoints already give a quintic
(a straight line) and the spline never needs fewer than two.
"""

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

DEGREE = 5
_ARC_TABLE_SPACING_M = 0.005
_ARC_TABLE_MIN_POINTS = 2001


@dataclass(frozen=True, slots=True)
class PathSpline:
    """r(u) through `waypoints_enu_m` at parameters `knots_u_m`; `arc_u_m`/`arc_s_m` tabulate s(u) in metres."""

    curve: BSpline
    waypoints_enu_m: np.ndarray
    knots_u_m: np.ndarray
    arc_u_m: np.ndarray
    arc_s_m: np.ndarray

    @property
    def length_m(self) -> float:
        return float(self.arc_s_m[-1])

    def u_at_arc_length(self, s_m: np.ndarray) -> np.ndarray:
        return np.interp(s_m, self.arc_s_m, self.arc_u_m)

    def evaluate(self, u_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """r(u) (N, 3) in metres, r'(u) (dimensionless) and r''(u) (1/m)."""
        return self.curve(u_m), self.curve(u_m, 1), self.curve(u_m, 2)

    def points_every(self, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
        """(u (N,), points (N, 3)) spaced at most `spacing_m` apart in arc length, both ends included."""
        count = max(2, int(np.ceil(self.length_m / spacing_m)) + 1)
        u_m = self.u_at_arc_length(np.linspace(0.0, self.length_m, count))
        return u_m, self.curve(u_m)

    def segment_of(self, u_m: np.ndarray) -> np.ndarray:
        """Index of the waypoint segment each parameter falls in, (N,) ints in [0, m-2]."""
        return np.clip(np.searchsorted(self.knots_u_m, u_m, side="right") - 1, 0, len(self.knots_u_m) - 2)


def fit_spline(waypoints_enu_m: np.ndarray) -> PathSpline:
    """The quintic interpolating spline through waypoints (m, 3), m >= 2 and no two consecutive equal."""
    points = np.asarray(waypoints_enu_m, dtype=float)
    steps_m = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if len(points) < 2 or np.any(steps_m <= 0.0):
        raise ValueError("a spline needs at least two waypoints, no two consecutive ones equal")
    knots_u_m = np.concatenate([[0.0], np.cumsum(steps_m)])
    first_dir = (points[1] - points[0]) / steps_m[0]
    last_dir = (points[-1] - points[-2]) / steps_m[-1]
    zero = np.zeros(3)
    curve = make_interp_spline(
        knots_u_m, points, k=DEGREE, bc_type=([(1, first_dir), (2, zero)], [(1, last_dir), (2, zero)])
    )
    count = max(_ARC_TABLE_MIN_POINTS, int(np.ceil(knots_u_m[-1] / _ARC_TABLE_SPACING_M)) + 1)
    arc_u_m = np.linspace(0.0, knots_u_m[-1], count)
    arc_s_m = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve(arc_u_m), axis=0), axis=1))])
    return PathSpline(curve, points.copy(), knots_u_m, arc_u_m, arc_s_m)
