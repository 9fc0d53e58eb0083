"""RRT* (Karaman and Frazzoli), as the seed paper runs it, with informed sampling on a switch.

Grows a tree from the start toward sampled free points, chooses each new node's cheapest free parent
among its neighbours within r(n), rewires the neighbours through it, and keeps going after the first
solution until the iteration count or the time budget is used up, recording the best cost over time.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gcs.planner.config import PlannerConfig
from gcs.planner.sampling import GoalBiasedSampler
from gcs.planner.tree import Tree
from gcs.planner.validity import MotionValidator, StateValidityChecker


@dataclass(frozen=True, slots=True)
class CostSample:
    """The best solution's length `cost_m` after `iteration` iterations, `time_s` into the run."""

    iteration: int
    time_s: float
    cost_m: float


@dataclass(frozen=True, slots=True)
class RrtStarResult:
    """What one run produced. `path_enu_m` is None when no node reached the goal."""

    path_enu_m: np.ndarray | None
    tree: Tree
    iterations: int
    first_solution_iteration: int | None
    first_solution_time_s: float | None
    planning_time_s: float
    cost_history: tuple[CostSample, ...]
    closest_approach_m: float  # smallest distance from any node to the goal
    state_checks: int
    motion_checks: int

    @property
    def cost_m(self) -> float:
        return math.inf if self.path_enu_m is None else path_length_m(self.path_enu_m)


class RrtStar:
    """One planning problem: start and goal in the inflated world, solved with a config and a generator."""

    def __init__(
        self,
        config: PlannerConfig,
        checker: StateValidityChecker,
        motion: MotionValidator,
        bounds_enu_m: tuple[np.ndarray, np.ndarray],
        clock: Callable[[], float],
    ) -> None:
        self.config = config
        self._checker = checker
        self._motion = motion
        self._bounds = bounds_enu_m
        self._clock = clock

    def solve(self, start_enu_m: np.ndarray, goal_enu_m: np.ndarray, rng: np.random.Generator) -> RrtStarResult:
        start = np.asarray(start_enu_m, dtype=float)
        goal = np.asarray(goal_enu_m, dtype=float)
        run = _Run(self.config, self._checker, self._motion, start, goal)
        sampler = GoalBiasedSampler(self.config, self._checker, start, goal, self._bounds, rng)
        began_s = self._clock()
        deadline_s = math.inf if self.config.time_budget_s is None else began_s + self.config.time_budget_s
        iteration = 0
        while iteration < self.config.max_iterations and self._clock() < deadline_s:
            iteration += 1
            if run.extend(sampler.sample(), iteration):
                cost_m = run.best_cost_m()
                if cost_m < run.best_m:
                    run.best_m = cost_m
                    sampler.set_best_cost(cost_m)
                    run.history.append(CostSample(iteration, self._clock() - began_s, cost_m))
        return run.result(iteration, self._clock() - began_s, self._checker.checks, self._motion.checks)


class _Run:
    """The state of one solve: the tree, the nodes that reach the goal, the best cost so far."""

    def __init__(
        self,
        config: PlannerConfig,
        checker: StateValidityChecker,
        motion: MotionValidator,
        start: np.ndarray,
        goal: np.ndarray,
    ) -> None:
        self.config = config
        self.checker = checker
        self.motion = motion
        self.goal = goal
        self.tree = Tree(start, config.max_iterations)
        self.goal_nodes: list[int] = []
        self.goal_gap_m: list[float] = []
        self.best_m = math.inf
        self.history: list[CostSample] = []
        self.closest_m = float(np.linalg.norm(goal - start))
        if self.closest_m <= config.goal_radius_m and motion.check_motion(start, goal):
            self.goal_nodes.append(0)
            self.goal_gap_m.append(self.closest_m)

    def extend(self, target: np.ndarray, iteration: int) -> bool:
        """One RRT* iteration toward `target`; True when a node was added."""
        tree = self.tree
        squared_m2 = tree.squared_distances(target)
        nearest = int(np.argmin(squared_m2))
        distance_m = math.sqrt(float(squared_m2[nearest]))
        if distance_m == 0.0:
            return False
        new = tree.pos_enu_m[nearest] + (target - tree.pos_enu_m[nearest]) * min(1.0, self.config.step_m / distance_m)
        if not self.checker.is_valid(new):
            return False
        radius_m = self.config.radius_m(tree.size)
        to_new_m2 = tree.squared_distances(new)
        near = np.flatnonzero(to_new_m2 <= radius_m * radius_m)
        if nearest not in near:
            near = np.append(near, nearest)
        free = self.motion.check_motions(new, tree.pos_enu_m[near])
        if not free[near == nearest][0]:
            return False  # the paper rejects a new node whose edge from its nearest node collides
        near, edge_m = near[free], np.sqrt(to_new_m2[near[free]])
        through_m = tree.cost_m[near] + edge_m
        best = int(np.argmin(through_m))
        node = tree.add(new, int(near[best]), float(through_m[best]), iteration)
        self._rewire(node, near, edge_m, iteration)
        self._note_goal(node)
        return True

    def _rewire(self, node: int, near: np.ndarray, edge_m: np.ndarray, iteration: int) -> None:
        tree = self.tree
        via_new_m = tree.cost_m[node] + edge_m
        for index in np.flatnonzero(via_new_m < tree.cost_m[near] - 1e-12):
            tree.rewire(int(near[index]), node, float(via_new_m[index]), iteration)

    def _note_goal(self, node: int) -> None:
        gap_m = float(np.linalg.norm(self.goal - self.tree.pos_enu_m[node]))
        self.closest_m = min(self.closest_m, gap_m)
        if gap_m <= self.config.goal_radius_m and self.motion.check_motion(self.tree.pos_enu_m[node], self.goal):
            self.goal_nodes.append(node)
            self.goal_gap_m.append(gap_m)

    def best_cost_m(self) -> float:
        if not self.goal_nodes:
            return math.inf
        return float(np.min(self.tree.cost_m[self.goal_nodes] + np.asarray(self.goal_gap_m)))

    def best_path(self) -> np.ndarray | None:
        if not self.goal_nodes:
            return None
        totals = self.tree.cost_m[self.goal_nodes] + np.asarray(self.goal_gap_m)
        path = self.tree.path_to(self.goal_nodes[int(np.argmin(totals))])
        return path if np.array_equal(path[-1], self.goal) else np.vstack([path, self.goal])

    def result(self, iterations: int, elapsed_s: float, state_checks: int, motion_checks: int) -> RrtStarResult:
        first = self.history[0] if self.history else None
        return RrtStarResult(
            path_enu_m=self.best_path(),
            tree=self.tree,
            iterations=iterations,
            first_solution_iteration=None if first is None else first.iteration,
            first_solution_time_s=None if first is None else first.time_s,
            planning_time_s=elapsed_s,
            cost_history=tuple(self.history),
            closest_approach_m=self.closest_m,
            state_checks=state_checks,
            motion_checks=motion_checks,
        )


def path_length_m(path_enu_m: np.ndarray) -> float:
    """Length of a polyline (k, 3) in metres."""
    return float(np.linalg.norm(np.diff(path_enu_m, axis=0), axis=1).sum())
