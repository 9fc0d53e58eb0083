"""The planner's parameters, declared in one typed config (as OMPL declares its planners' parameters).

`PlannerConfig.paper(d)` is the seed paper's adaptive RRT* for a start-goal distance d; `best(d)` switches
on what the benchmark (tools/bench_planner.py) shows to win. Every field can be overridden with
`dataclasses.replace`.
"""

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

PlannerName = Literal["paper", "best"]
BEST_CONVERGE_ITERATIONS = 600


@dataclass(frozen=True, slots=True)
class PlannerConfig:
    """RRT* and path-simplification parameters. Lengths in metres, times in seconds."""

    name: str
    max_iterations: int
    step_m: float  # steer: a new node is at most this far from its nearest node
    goal_radius_m: float  # a node this close to the goal with a free segment to it solves the problem
    search_radius_m: float  # cap of the rewiring radius r(n)
    min_radius_m: float  # floor of r(n)
    gamma_m: float  # r(n) = gamma * (ln n / n)^(1/3), clipped to [min_radius_m, search_radius_m]
    goal_bias: float = 0.15  # probability of sampling the goal itself
    max_neighbours: int = 0  # choose-parent and rewiring consider at most this many nearest within r(n) (0: all)
    goal_bias_after_solution: bool = True  # keep sampling the goal once a solution exists
    goal_reach_m: float = 0.0  # beyond goal_radius_m, a new node this close to the goal (bidirectional: to the other
                               # tree's nearest node) with a free straight line to it reaches it too
    bridge_fraction: float = 0.0  # share of samples from the bridge test (narrow passages) until the first solution
    bridge_sigma_m: float = 0.6  # spread of the bridge test's segment ends
    bridge_after_samples: int = 512  # plain sampling first: most maps are solved before the bridge test pays
    informed: bool = False  # after the first solution, sample only where a better path can pass
    bidirectional: bool = False  # grow a second tree from the goal and join the two wherever a segment is free
    connect_iterations: int = 0  # bidirectional: RRT-Connect's greedy steps, no rewiring, until the first solution
                                 # or for this many iterations (a narrow passage needs RRT* steps and the bridge test)
    greedy_start_iterations: int = 0  # bidirectional: before RRT*, RRT-Connect alone on trees of its own until it
                                      # finds a path or for this many iterations; that path is the first solution,
                                      # kept until RRT* finds a shorter one (0: none)
    sample_batch: int = 64  # samples drawn from the generator at a time
    time_budget_s: float | None = None  # stop growing after this long, even before max_iterations
    converge_iterations: int = 0  # after the first solution, stop at the first checkpoint this many iterations
                                  # apart where the best cost fell by less than converge_fraction (0: never)
    converge_fraction: float = 0.005
    regrow_unsolved: int = 0  # no solution: grow a fresh tree with twice the iterations, up to this many times
    reduce_vertices: bool = False  # greedy removal of every vertex its neighbours can skip
    shortcut_iterations: int = 0  # random shortcut attempts after the vertex reduction
    shortcut_continuous: bool = False  # shortcut between points anywhere on the path, not only vertices
    tighten_rounds: int = 0  # rounds pulling every vertex toward its neighbours' chord while free
    tighten_spacing_m: float = 0.25  # the path is split to at most this before pulling it taut
    spline_spacing_m: float = 0.0  # split the shortcut path's segments to at most this before fitting the spline
    curvature_speed_limit: bool = False  # slow down in curves (lateral acceleration) instead of only scaling time

    @staticmethod
    def paper(distance_m: float) -> "PlannerConfig":
        """The seed paper's adaptive parameters for start-goal distance `distance_m` (course-p2a.md section 8),
        with the seed code's 200 random vertex shortcuts."""
        step_m = min(1.5, distance_m / 10.0)
        search_radius_m = 4.6 * step_m
        return PlannerConfig(
            name="paper",
            max_iterations=max(4500, max(1000, math.floor(150.0 * distance_m))),
            step_m=step_m,
            goal_radius_m=max(0.8, min(1.5, distance_m / 15.0)),
            search_radius_m=search_radius_m,
            min_radius_m=1.5 * step_m,
            gamma_m=max(search_radius_m, 2.0 * step_m),
            shortcut_iterations=200,
        )

    @staticmethod
    def best(distance_m: float) -> "PlannerConfig":
        """The paper's parameters with a wider early rewiring radius over at most 64 neighbours, plus a
        second tree from the goal joined wherever it can see the first, a first solution from RRT-Connect
        alone, an RRT-Connect start, bridge-test
        then informed sampling, a stop once the best cost has converged, vertex reduction, continuous
        shortcuts, pulling the path taut, evenly spaced spline knots, curvature-limited timing, and more
        iterations when the first trees find no path (a narrow slot can need them)."""
        paper = PlannerConfig.paper(distance_m)
        return dataclasses.replace(
            paper,
            name="best",
            # Three times the paper's rewiring radius while the trees are young (it shrinks to the same
            # floor): early rewiring sets the trees' structure, and large forests end 2-4 % shorter.
            search_radius_m=3.0 * paper.search_radius_m,
            gamma_m=3.0 * paper.gamma_m,
            max_neighbours=64,  # the wide radius holds hundreds of nodes in a small map; the nearest 64 do the work
            goal_bias_after_solution=False,
            goal_reach_m=distance_m,
            bidirectional=True,
            # RRT-Connect first, on trees of its own: in a zigzag of narrow gaps it finds a path in a few
            # hundred cheap greedy steps where RRT* needs more than a thousand. RRT* then starts afresh, as it
            # would without it: trees grown greedily steer the rewiring into worse routes (the course's map1).
            greedy_start_iterations=1500,
            connect_iterations=32,
            informed=True,
            bridge_fraction=0.15,
            bridge_after_samples=128,
            reduce_vertices=True,
            shortcut_iterations=300,
            shortcut_continuous=True,
            tighten_rounds=60,
            spline_spacing_m=0.5,
            curvature_speed_limit=True,
            regrow_unsolved=2,
            converge_iterations=BEST_CONVERGE_ITERATIONS,
        )

    @staticmethod
    def named(name: PlannerName, distance_m: float) -> "PlannerConfig":
        if name == "paper":
            return PlannerConfig.paper(distance_m)
        if name == "best":
            return PlannerConfig.best(distance_m)
        raise ValueError(f"unknown planner {name!r}: use 'paper' or 'best'")

    def radius_m(self, node_count: int) -> float:
        """The rewiring radius r(n) for a tree of `node_count` nodes."""
        if node_count <= 1:
            return max(self.min_radius_m, self.search_radius_m)
        shrinking = self.gamma_m * (math.log(node_count) / node_count) ** (1.0 / 3.0)
        return min(self.search_radius_m, max(self.min_radius_m, shrinking))

    def describe(self) -> str:
        """One line `name: field=value ...`, printed with the result."""
        fields = " ".join(
            f"{field.name}={_format(getattr(self, field.name))}"
            for field in dataclasses.fields(self)
            if field.name != "name"
        )
        return f"{self.name}: {fields}"

    def as_dict(self) -> dict[str, object]:
        return dataclasses.asdict(self)


def _format(value: object) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)
