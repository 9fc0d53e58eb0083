"""The states RRT* grows toward: free points with goal bias, the bridge test for narrow passages, and
informed sampling once a solution exists.

Samples are drawn from the injected generator in batches (numpy pays per call, not per point) and
handed out one at a time, so the same seed gives the same sequence.
"""

import math

import numpy as np

from gcs.planner.config import PlannerConfig
from gcs.planner.validity import StateValidityChecker

_BRIDGE_BOX_TESTS = 250_000  # point-box tests a batch's bridge test may spend: its cost is bounded in any map


class GoalBiasedSampler:
    """Uniform free points inside `bounds_enu_m` (min, max corners); the goal with probability `goal_bias`;
    bridge-test points in narrow passages while no solution has been found after a while, and informed
    ones after the first solution, when asked."""

    def __init__(
        self,
        config: PlannerConfig,
        checker: StateValidityChecker,
        start_enu_m: np.ndarray,
        goal_enu_m: np.ndarray,
        bounds_enu_m: tuple[np.ndarray, np.ndarray],
        rng: np.random.Generator,
    ) -> None:
        self._config = config
        self._checker = checker
        self._rng = rng
        self._start = np.asarray(start_enu_m, dtype=float)
        self._goal = np.asarray(goal_enu_m, dtype=float)
        self._box_min, self._box_max = (np.asarray(b, dtype=float) for b in bounds_enu_m)
        self._ellipse = _ProlateSpheroid(self._start, self._goal)
        self._best_cost_m = math.inf
        self._batch = np.empty((0, 3))
        self._goal_flags = np.empty(0, dtype=bool)
        self._next = 0
        self._drawn = 0
        blocks = max(1, len(checker.world.blocks))
        self._bridge_pairs = min(4096, _BRIDGE_BOX_TESTS // (3 * blocks))
        self._bridge_spare = np.empty((0, 3))

    def set_best_cost(self, cost_m: float) -> None:
        """The length of the best solution so far: informed sampling draws only where a shorter one can pass."""
        self._best_cost_m = cost_m

    def sample(self, biased_toward_enu_m: np.ndarray | None = None) -> np.ndarray:
        """The next state; a goal-biased draw is `biased_toward_enu_m` when given (a tree grown from the
        goal is biased toward the start), else the goal."""
        if self._next >= len(self._batch):
            self._refill()
        index = self._next
        self._next += 1
        if self._goal_flags[index]:
            return self._goal if biased_toward_enu_m is None else biased_toward_enu_m
        return self._batch[index]

    def _refill(self) -> None:
        size = self._config.sample_batch
        solved = math.isfinite(self._best_cost_m)
        bias = self._config.goal_bias if (not solved or self._config.goal_bias_after_solution) else 0.0
        self._goal_flags = self._rng.random(size) < bias
        if solved and self._config.informed:
            self._batch = self._free_points(size, self._informed_candidates)
        elif not solved and self._config.bridge_fraction > 0.0 and self._drawn >= self._config.bridge_after_samples:
            bridges = self._bridges(round(size * self._config.bridge_fraction))
            mixed = np.vstack([bridges, self._free_points(size - len(bridges), self._uniform_candidates)])
            self._batch = mixed[self._rng.permutation(size)]
        else:
            self._batch = self._free_points(size, self._uniform_candidates)
        self._next = 0
        self._drawn += size

    def _free_points(self, size: int, candidates) -> np.ndarray:
        found: list[np.ndarray] = []
        count = 0
        while count < size:
            points = candidates(2 * size)
            points = points[self._checker.are_valid(points)] if len(points) else points
            found.append(points)
            count += len(points)
        return np.concatenate(found)[:size]

    def _uniform_candidates(self, size: int) -> np.ndarray:
        return self._rng.uniform(self._box_min, self._box_max, size=(size, 3))

    def _bridges(self, most: int) -> np.ndarray:
        """Up to `most` bridge-test points, the ones a round found beyond an earlier batch's share first: where
        passages are many (a zigzag of walls) one round finds two batches' worth, and a round is most of a
        batch's cost."""
        if len(self._bridge_spare) < most:
            self._bridge_spare = np.vstack([self._bridge_spare, self._bridge_points(most)])
        taken, self._bridge_spare = self._bridge_spare[:most], self._bridge_spare[most:]
        return taken

    def _bridge_points(self, most: int) -> np.ndarray:
        """The free midpoints of one round of the bridge test, at least 8 * `most` short random segments: those
        whose two ends are both blocked. They concentrate in narrow passages (a slot between two blocks,
        a gap under a beam) that uniform sampling almost never hits; in open maps few pass, at a bounded cost."""
        ends = self._rng.uniform(self._box_min, self._box_max, size=(max(8 * most, self._bridge_pairs), 3))
        other = ends + self._rng.normal(0.0, self._config.bridge_sigma_m, size=ends.shape)
        blocked = ~self._checker.are_valid(ends)
        blocked[blocked] = ~self._checker.are_valid(other[blocked])  # the other end matters only where one is blocked
        middle = 0.5 * (ends[blocked] + other[blocked])
        return middle[self._checker.are_valid(middle)] if len(middle) else middle

    def _informed_candidates(self, size: int) -> np.ndarray:
        # Sample whichever of the box and the spheroid is smaller, rejecting by the other one.
        if self._ellipse.volume_m3(self._best_cost_m) < np.prod(self._box_max - self._box_min):
            points = self._ellipse.sample(self._rng, self._best_cost_m, size)
            inside = np.all((points > self._box_min) & (points < self._box_max), axis=1)
            return points[inside]
        points = self._uniform_candidates(size)
        return points[self._ellipse.contains(points, self._best_cost_m)]


class _ProlateSpheroid:
    """Points x with |x - start| + |x - goal| <= cost: where a path of length `cost` can pass."""

    def __init__(self, start_enu_m: np.ndarray, goal_enu_m: np.ndarray) -> None:
        self._start = start_enu_m
        self._goal = goal_enu_m
        self._centre = 0.5 * (start_enu_m + goal_enu_m)
        self._c_min = float(np.linalg.norm(goal_enu_m - start_enu_m))
        self._rotation = _frame_with_first_axis(goal_enu_m - start_enu_m)

    def _semi_axes(self, cost_m: float) -> tuple[float, float]:
        cost_m = max(cost_m, self._c_min)
        return 0.5 * cost_m, 0.5 * math.sqrt(cost_m * cost_m - self._c_min * self._c_min)

    def volume_m3(self, cost_m: float) -> float:
        major, minor = self._semi_axes(cost_m)
        return 4.0 / 3.0 * math.pi * major * minor * minor

    def sample(self, rng: np.random.Generator, cost_m: float, size: int) -> np.ndarray:
        major, minor = self._semi_axes(cost_m)
        direction = rng.standard_normal((size, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        ball = direction * rng.random((size, 1)) ** (1.0 / 3.0)
        return self._centre + (ball * np.array([major, minor, minor])) @ self._rotation.T

    def contains(self, points_enu_m: np.ndarray, cost_m: float) -> np.ndarray:
        to_start = np.linalg.norm(points_enu_m - self._start, axis=1)
        to_goal = np.linalg.norm(points_enu_m - self._goal, axis=1)
        return to_start + to_goal <= cost_m


def _frame_with_first_axis(axis: np.ndarray) -> np.ndarray:
    """A rotation matrix whose first column is `axis` normalised (identity for a zero axis)."""
    norm = float(np.linalg.norm(axis))
    if norm == 0.0:
        return np.eye(3)
    first = axis / norm
    helper = np.array([0.0, 0.0, 1.0]) if abs(first[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    second = np.cross(helper, first)
    second /= np.linalg.norm(second)
    return np.column_stack([first, second, np.cross(first, second)])

