"""RRT* (Karaman and Frazzoli), as the seed paper runs it, with informed sampling and a bidirectional
variant on switches.

Grows a tree from the start toward sampled free points, chooses each new node's cheapest free parent
among its neighbours within r(n), rewires the neighbours through it, and keeps going after the first
solution until the iteration count or the time budget is used up, or (`converge_iterations`) until the best
cost stops falling, recording the best cost over time.
Bidirectional (as B-RRT* and RRT*-Connect do), a second tree grows from the goal, the two take turns,
and each new node is joined to the other tree's nodes near it wherever the segment is free. With
`connect_iterations`, until the first solution (or for that many iterations) both trees grow as in
RRT-Connect (as AORRTC starts): greedily toward the sample, then the other tree toward the new tip, each
a chain of steps from the nearest node up to the first obstacle, checked one step at a time up to it.
With `greedy_start_iterations`, RRT-Connect first runs alone, on trees of its own, until it finds a path:
that is the first solution, and the result's path until RRT* (started afresh) finds a shorter one.
"""

import dataclasses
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
    trees: tuple[Tree, ...]  # from the start, then (bidirectional) from the goal
    iterations: int
    first_solution_iteration: int | None
    first_solution_time_s: float | None
    planning_time_s: float
    cost_history: tuple[CostSample, ...]
    closest_approach_m: float  # smallest distance from any node to the goal (bidirectional: to the other tree)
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
        """The iteration count (`max_iterations`) and the time budget cover the greedy start and RRT* together. RRT*
        grows trees of its own, and its convergence stop counts from its own first solution."""
        start = np.asarray(start_enu_m, dtype=float)
        goal = np.asarray(goal_enu_m, dtype=float)
        began_s = self._clock()
        deadline_s = math.inf if self.config.time_budget_s is None else began_s + self.config.time_budget_s
        greedy = self._greedy_start(start, goal, rng, began_s, deadline_s)
        run = _Run(self.config, self._checker, self._motion, start, goal, greedy.iterations)
        sampler = GoalBiasedSampler(self.config, self._checker, start, goal, self._bounds, rng)
        iteration = greedy.iterations
        convergence = _Convergence(self.config.converge_iterations, self.config.converge_fraction)
        while iteration < self.config.max_iterations and self._clock() < deadline_s:
            iteration += 1
            if run.grow(sampler, iteration):
                cost_m = run.best_cost_m()
                if cost_m < run.best_m:
                    run.best_m = cost_m
                    sampler.set_best_cost(cost_m)
                    run.history.append(CostSample(iteration, self._clock() - began_s, cost_m))
            if convergence.reached(iteration, run.best_m):
                break
        result = run.result(iteration, self._clock() - began_s, self._checker.checks, self._motion.checks)
        return result if greedy.found is None else _with_greedy_path(*greedy.found, result)

    def _greedy_start(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator, began_s: float,
                      deadline_s: float) -> "_GreedyStart":
        """RRT-Connect alone, on trees of its own, until its first path or `greedy_start_iterations`."""
        limit = min(self.config.greedy_start_iterations, self.config.max_iterations)
        if not self.config.bidirectional or limit <= 0:
            return _GreedyStart(0, None)
        config = dataclasses.replace(self.config, connect_iterations=limit)
        run = _Run(config, self._checker, self._motion, start, goal)
        sampler = GoalBiasedSampler(config, self._checker, start, goal, self._bounds, rng)
        iteration = 0
        while iteration < limit and run.connections.count == 0 and self._clock() < deadline_s:
            iteration += 1
            run.grow(sampler, iteration)
        path = run.best_path()
        if path is None:
            return _GreedyStart(iteration, None)
        return _GreedyStart(iteration, (path, CostSample(iteration, self._clock() - began_s, run.best_cost_m())))


@dataclass(frozen=True, slots=True)
class _GreedyStart:
    """The iterations the greedy start used, and the path it found with when (None: no path)."""

    iterations: int
    found: tuple[np.ndarray, CostSample] | None


def _with_greedy_path(path_enu_m: np.ndarray, found: CostSample, result: RrtStarResult) -> RrtStarResult:
    """RRT*'s result with the greedy start's path as its first solution, and as its path unless RRT* found a shorter
    one; the history keeps only RRT*'s costs below that path's."""
    shorter = tuple(sample for sample in result.cost_history if sample.cost_m < found.cost_m)
    return dataclasses.replace(
        result,
        path_enu_m=result.path_enu_m if shorter else path_enu_m,
        first_solution_iteration=found.iteration,
        first_solution_time_s=found.time_s,
        cost_history=(found, *shorter),
    )


class _Convergence:
    """Has the best cost stopped falling? Checked every `every` iterations from the first solution: converged
    when it fell by less than `fraction` of itself since the last checkpoint. Counted in iterations, not
    seconds, so a seed still fixes the plan on any machine."""

    def __init__(self, every: int, fraction: float) -> None:
        self._every = every
        self._fraction = fraction
        self._next_check = 0
        self._checkpoint_m = math.inf

    def reached(self, iteration: int, best_m: float) -> bool:
        if self._every <= 0 or not math.isfinite(best_m):
            return False
        if not math.isfinite(self._checkpoint_m):
            self._checkpoint_m, self._next_check = best_m, iteration + self._every
            return False
        if iteration < self._next_check:
            return False
        converged = self._checkpoint_m - best_m < self._fraction * best_m
        self._checkpoint_m, self._next_check = best_m, iteration + self._every
        return converged


class _Run:
    """The state of one solve: the tree from the start (and, bidirectional, the tree from the goal), the
    connections that join start to goal, the best cost so far."""

    def __init__(
        self,
        config: PlannerConfig,
        checker: StateValidityChecker,
        motion: MotionValidator,
        start: np.ndarray,
        goal: np.ndarray,
        begins_after: int = 0,
    ) -> None:
        """`begins_after`: the iterations spent before this run (the greedy start's); its own count from the next."""
        self.config = config
        self.checker = checker
        self.motion = motion
        self.goal = goal
        self._begins_after = begins_after
        roots = (start, goal) if config.bidirectional else (start,)
        self.trees = tuple(Tree(root, config.max_iterations) for root in roots)
        self.connections = _Connections()
        self.best_m = math.inf
        self.history: list[CostSample] = []
        self.closest_m = float(np.linalg.norm(goal - start))
        if (config.bidirectional or self.closest_m <= self._goal_reach_m()) and motion.check_motion(start, goal):
            self._connect(0, 0 if config.bidirectional else -1, self.closest_m)

    def _goal_reach_m(self) -> float:
        return max(self.config.goal_radius_m, self.config.goal_reach_m)

    def grow(self, sampler: GoalBiasedSampler, iteration: int) -> bool:
        """One iteration: extend a tree toward a sample (the trees take turns); True when a node was added.
        `iteration` counts the whole solve (the trees' events carry it); the turns and the RRT-Connect phase count
        this run's own."""
        side = (iteration - self._begins_after - 1) % len(self.trees)
        other_root = self.trees[1 - side].pos_enu_m[0] if len(self.trees) == 2 else None
        target = sampler.sample(other_root)
        if not self._connecting(iteration):
            return self._extend(side, target, iteration) is not None
        tip = self._chain(self.trees[side], target, iteration)
        if tip is None:
            return False
        if len(self.trees) == 2:
            self._join_trees(side, tip)
            self._connect_toward(1 - side, self.trees[side].pos_enu_m[tip], iteration)
        else:
            self._note_goal(tip)
        return True

    def _connecting(self, iteration: int) -> bool:
        """RRT-Connect's phase: no solution yet, within `connect_iterations`. Both trees grow greedily toward
        their targets (the sample, the other tree's new tip) without rewiring: the first solution comes in
        fewer checks, and the rewiring that follows repairs the trees' costs where the informed samples land."""
        return iteration - self._begins_after <= self.config.connect_iterations and self.connections.count == 0

    def _extend(self, side: int, target: np.ndarray, iteration: int) -> int | None:
        """The RRT* step of tree `side` toward `target`: steer, choose the cheapest free parent, rewire, then
        join the other tree or reach the goal; the new node or None.

        The edges to the neighbours and (bidirectional) the joins to the other tree start at the new node, so
        they are checked as one batch: numpy pays per call more than per segment."""
        tree = self.trees[side]
        squared_m2 = tree.squared_distances(target)
        nearest = int(squared_m2.argmin())
        distance_m = math.sqrt(float(squared_m2[nearest]))
        if distance_m == 0.0:
            return None
        # Steered on plain floats (the same operations as numpy's, so the same bits): most steps in a cluttered
        # map end inside an obstacle, and are then done without building an array.
        scale = min(1.0, self.config.step_m / distance_m)
        (px, py, pz), (tx, ty, tz) = tree.pos_enu_m[nearest].tolist(), target.tolist()
        steered = (px + (tx - px) * scale, py + (ty - py) * scale, pz + (tz - pz) * scale)
        if not self.checker.is_valid(steered):
            return None
        new = np.array(steered)
        to_new_m2 = tree.squared_distances(new)
        near = self._nearest_within(to_new_m2, self.config.radius_m(tree.size))
        if nearest not in near:
            near = np.append(near, nearest)
        joins = self._join_candidates(side, new) if len(self.trees) == 2 else None
        ends = tree.pos_enu_m[near] if joins is None else np.concatenate([tree.pos_enu_m[near], joins.local_enu_m])
        free = self.motion.check_motions(new, ends)
        free, joins_free = free[: len(near)], free[len(near) :]
        if not free[near == nearest][0]:
            return None  # the paper rejects a new node whose edge from its nearest node collides
        near, edge_m = near[free], np.sqrt(to_new_m2[near[free]])
        through_m = tree.cost_m[near] + edge_m
        best = int(through_m.argmin())
        node = tree.add(new, int(near[best]), float(through_m[best]), iteration)
        via_new_m = tree.cost_m[node] + edge_m
        for index in (via_new_m < tree.cost_m[near] - 1e-12).nonzero()[0]:
            tree.rewire(int(near[index]), node, float(via_new_m[index]), iteration)
        if joins is None:
            self._note_goal(node)
        else:
            self._join(side, node, joins, joins_free)
        return node

    def _nearest_within(self, squared_m2: np.ndarray, radius_m: float) -> np.ndarray:
        """Indices of the nodes within `radius_m`, only the `max_neighbours` nearest of them when capped."""
        near = (squared_m2 <= radius_m * radius_m).nonzero()[0]
        cap = self.config.max_neighbours
        if cap and len(near) > cap:
            near = near[np.argpartition(squared_m2[near], cap - 1)[:cap]]
        return near

    def _note_goal(self, node: int) -> None:
        point = self.trees[0].pos_enu_m[node]
        gap_m = float(np.linalg.norm(self.goal - point))
        self.closest_m = min(self.closest_m, gap_m)
        if gap_m <= self._goal_reach_m() and self.motion.check_motion(point, self.goal):
            self._connect(node, -1, gap_m)

    def _join_candidates(self, side: int, point: np.ndarray) -> "_JoinCandidates":
        """The other tree's nodes a new node at `point` of tree `side` may join: those within the rewiring
        radius, and its nearest one when within reach."""
        other = self.trees[1 - side]
        squared_m2 = other.squared_distances(point)
        nearest = int(squared_m2.argmin())
        local = self._nearest_within(squared_m2, self.config.radius_m(other.size))
        far = nearest if nearest not in local and squared_m2[nearest] <= self._goal_reach_m() ** 2 else -1
        return _JoinCandidates(local, other.pos_enu_m[local], far, other.pos_enu_m[far] if far >= 0 else None,
                               squared_m2, math.sqrt(float(squared_m2[nearest])))

    def _far_join_free(self, point: np.ndarray, joins: "_JoinCandidates") -> bool:
        # Alone, not in the batch: its segment would widen the batch's bounding box over the whole map.
        return joins.far_enu_m is not None and self.motion.check_motion(point, joins.far_enu_m)

    def _join(self, side: int, node: int, joins: "_JoinCandidates", local_free: np.ndarray) -> None:
        """Join `node` to the candidate whose segment is free (`local_free` for the local ones, as checked in a
        batch) and cheapest as the costs stand now: the others share this node's cost-to-come."""
        self.closest_m = min(self.closest_m, joins.nearest_m)
        candidates = joins.local[local_free]
        if self._far_join_free(self.trees[side].pos_enu_m[node], joins):
            candidates = np.append(candidates, joins.far)
        if len(candidates) == 0:
            return
        gap_m = np.sqrt(joins.squared_m2[candidates])
        best = int((self.trees[1 - side].cost_m[candidates] + gap_m).argmin())
        start_node, goal_node = (node, int(candidates[best])) if side == 0 else (int(candidates[best]), node)
        self._connect(start_node, goal_node, float(gap_m[best]))

    def _join_trees(self, side: int, node: int) -> None:
        """Join node `node` of tree `side` to the other tree wherever the segment is free (see `_join`)."""
        point = self.trees[side].pos_enu_m[node]
        joins = self._join_candidates(side, point)
        self._join(side, node, joins, self.motion.check_motions(point, joins.local_enu_m))

    def _connect_toward(self, side: int, target: np.ndarray, iteration: int) -> None:
        """Grow tree `side` from its nearest node toward `target` as far as free; its tip then tries to join."""
        tip = self._chain(self.trees[side], target, iteration)
        if tip is not None:
            self._join_trees(side, tip)

    def _chain(self, tree: Tree, target: np.ndarray, iteration: int) -> int | None:
        """RRT-Connect's CONNECT: nodes a step apart from the nearest node toward `target`, up to the last
        one before the first obstacle (checked in order, up to the first blocked step); the tip, or None when
        none is free."""
        squared_m2 = tree.squared_distances(target)
        nearest = int(np.argmin(squared_m2))
        distance_m = math.sqrt(float(squared_m2[nearest]))
        if distance_m == 0.0:
            return None
        steps = max(1, math.ceil(distance_m / self.config.step_m))
        along = np.arange(steps + 1)[:, None] / steps
        points = tree.pos_enu_m[nearest] + along * (target - tree.pos_enu_m[nearest])
        reached = self.motion.free_prefix(points)
        if reached == 0:
            return None
        node, cost_m = nearest, float(tree.cost_m[nearest])
        for point in points[1 : reached + 1]:
            cost_m += distance_m / steps
            node = tree.add(point, node, cost_m, iteration)
        return node

    def _connect(self, start_node: int, goal_node: int, gap_m: float) -> None:
        self.connections.add(start_node, goal_node, gap_m)

    def _totals_m(self) -> np.ndarray:
        """The length of every connection's path, with the costs-to-come as rewiring has left them."""
        joins = self.connections
        totals = self.trees[0].cost_m[joins.start_nodes] + joins.gaps_m
        if len(self.trees) == 2:
            totals += self.trees[1].cost_m[joins.goal_nodes]
        return totals

    def best_cost_m(self) -> float:
        return float(np.min(self._totals_m())) if self.connections.count else math.inf

    def best_path(self) -> np.ndarray | None:
        if not self.connections.count:
            return None
        best = int(np.argmin(self._totals_m()))
        to_start = self.trees[0].path_to(int(self.connections.start_nodes[best]))
        to_goal = (self.trees[1].path_to(int(self.connections.goal_nodes[best]))[::-1] if len(self.trees) == 2
                   else self.goal[None, :])
        path = np.vstack([to_start, to_goal])
        keep = np.concatenate([[True], np.any(path[1:] != path[:-1], axis=1)])  # the goal node may be the goal
        return path[keep]

    def result(self, iterations: int, elapsed_s: float, state_checks: int, motion_checks: int) -> RrtStarResult:
        first = self.history[0] if self.history else None
        return RrtStarResult(
            path_enu_m=self.best_path(),
            trees=self.trees,
            iterations=iterations,
            first_solution_iteration=None if first is None else first.iteration,
            first_solution_time_s=None if first is None else first.time_s,
            planning_time_s=elapsed_s,
            cost_history=tuple(self.history),
            closest_approach_m=self.closest_m,
            state_checks=state_checks,
            motion_checks=motion_checks,
        )


@dataclass(frozen=True, slots=True)
class _JoinCandidates:
    """The other tree's nodes `local` within the rewiring radius, at `local_enu_m`, and `far`, its nearest
    node beyond the radius but within reach (-1: none), at `far_enu_m`; `squared_m2` from the point to all
    its nodes, `nearest_m` to its nearest."""

    local: np.ndarray
    local_enu_m: np.ndarray
    far: int
    far_enu_m: np.ndarray | None
    squared_m2: np.ndarray
    nearest_m: float


class _Connections:
    """Start-tree node `start_nodes[i]` joined to goal-tree node `goal_nodes[i]` (the goal itself, index -1,
    with one tree) by a free segment `gaps_m[i]` long; arrays that double when full (one join an iteration)."""

    def __init__(self) -> None:
        self.count = 0
        self._start = np.zeros(64, dtype=np.int64)
        self._goal = np.zeros(64, dtype=np.int64)
        self._gap_m = np.zeros(64)

    def add(self, start_node: int, goal_node: int, gap_m: float) -> None:
        if self.count == len(self._start):
            self._start, self._goal = (np.concatenate([a, np.zeros_like(a)]) for a in (self._start, self._goal))
            self._gap_m = np.concatenate([self._gap_m, np.zeros_like(self._gap_m)])
        self._start[self.count], self._goal[self.count], self._gap_m[self.count] = start_node, goal_node, gap_m
        self.count += 1

    @property
    def start_nodes(self) -> np.ndarray:
        return self._start[: self.count]

    @property
    def goal_nodes(self) -> np.ndarray:
        return self._goal[: self.count]

    @property
    def gaps_m(self) -> np.ndarray:
        return self._gap_m[: self.count]


def path_length_m(path_enu_m: np.ndarray) -> float:
    """Length of a polyline (k, 3) in metres."""
    return float(np.linalg.norm(np.diff(path_enu_m, axis=0), axis=1).sum())
