"""RRT*: the paper's adaptive parameters, determinism per seed, free paths, consistent costs after rewiring."""

import dataclasses
import math
import time

import numpy as np
import pytest

from gcs.planner.config import PlannerConfig
from gcs.planner.rrt_star import RrtStar, _Run, path_length_m
from gcs.planner.sampling import GoalBiasedSampler
from gcs.planner.validity import MotionValidator, StateValidityChecker
from gcs.planning import PlanOptions, plan_flight
from sim.errors import UserError
from sim.world import Block, Box, World, WorldMap, load_map
from tests.conftest import SHIPPED_MAPS_DIR

pytestmark = pytest.mark.unit


def solve(world: World, start, goal, config: PlannerConfig, seed: int):
    planner = RrtStar(
        config,
        StateValidityChecker(world),
        MotionValidator(world),
        (world.free_min_m, world.free_max_m),
        time.perf_counter,
    )
    return planner.solve(np.asarray(start, float), np.asarray(goal, float), np.random.default_rng(seed))


@pytest.fixture(scope="module")
def window_world() -> World:
    return World(load_map(SHIPPED_MAPS_DIR / "window.txt"), margin_m=0.5)


def small(name: str, world: World, iterations: int = 600) -> PlannerConfig:
    distance_m = float(np.linalg.norm(world.world_map.goal_enu_m - world.world_map.start_enu_m))
    return dataclasses.replace(PlannerConfig.named(name, distance_m), max_iterations=iterations)


def test_paper_parameters_follow_the_start_goal_distance() -> None:
    config = PlannerConfig.paper(42.89)  # map4's start-goal distance (course-p2a.md section 8)
    assert config.max_iterations == 6433
    assert config.step_m == pytest.approx(1.5)
    assert config.goal_radius_m == pytest.approx(1.5)
    assert config.search_radius_m == pytest.approx(6.9)
    assert config.goal_bias == 0.15
    short = PlannerConfig.paper(4.0)
    assert (short.max_iterations, short.step_m, short.goal_radius_m) == (4500, pytest.approx(0.4), 0.8)


def test_rewiring_radius_shrinks_within_its_bounds() -> None:
    config = PlannerConfig.paper(20.0)
    radii = [config.radius_m(n) for n in (1, 2, 10, 100, 1000, 100000)]
    assert radii[0] == config.search_radius_m
    assert all(config.min_radius_m <= r <= config.search_radius_m for r in radii)
    assert radii[2] > radii[3] > radii[4] >= radii[5]


@pytest.mark.parametrize("name", ["paper", "best"])
def test_same_seed_same_tree_and_path(window_world: World, name: str) -> None:
    start, goal = window_world.world_map.start_enu_m, window_world.world_map.goal_enu_m
    first = solve(window_world, start, goal, small(name, window_world), seed=7)
    again = solve(window_world, start, goal, small(name, window_world), seed=7)
    other = solve(window_world, start, goal, small(name, window_world), seed=8)
    assert first.path_enu_m is not None
    np.testing.assert_array_equal(first.path_enu_m, again.path_enu_m)
    for tree, same in zip(first.trees, again.trees, strict=True):
        np.testing.assert_array_equal(tree.parent[: tree.size], same.parent[: same.size])
    assert first.trees[0].size != other.trees[0].size or not np.array_equal(first.path_enu_m, other.path_enu_m)


@pytest.mark.parametrize("name", ["paper", "best"])
def test_path_is_free_and_joins_start_to_goal(window_world: World, name: str) -> None:
    start, goal = window_world.world_map.start_enu_m, window_world.world_map.goal_enu_m
    result = solve(window_world, start, goal, small(name, window_world), seed=1)
    path = result.path_enu_m
    np.testing.assert_array_equal(path[0], start)
    np.testing.assert_array_equal(path[-1], goal)
    assert window_world.segments_free(path[:-1], path[1:]).all()
    assert result.cost_m == pytest.approx(result.cost_history[-1].cost_m)
    assert result.first_solution_iteration is not None and result.first_solution_time_s <= result.planning_time_s


def test_costs_after_rewiring_are_the_lengths_along_the_parents(window_world: World) -> None:
    start, goal = window_world.world_map.start_enu_m, window_world.world_map.goal_enu_m
    (tree,) = solve(window_world, start, goal, small("paper", window_world, 1500), seed=3).trees
    rewires = len(tree.events) - (tree.size - 1)
    assert rewires > 0
    children = np.arange(1, tree.size)
    edge_m = np.linalg.norm(tree.pos_enu_m[children] - tree.pos_enu_m[tree.parent[children]], axis=1)
    np.testing.assert_allclose(tree.cost_m[children], tree.cost_m[tree.parent[children]] + edge_m, atol=1e-9)


def test_best_cost_never_increases(window_world: World) -> None:
    start, goal = window_world.world_map.start_enu_m, window_world.world_map.goal_enu_m
    history = solve(window_world, start, goal, small("best", window_world, 1500), seed=2).cost_history
    costs = [sample.cost_m for sample in history]
    assert len(costs) >= 2 and costs == sorted(costs, reverse=True)
    assert [s.iteration for s in history] == sorted(s.iteration for s in history)


def test_best_grows_a_tree_from_each_end_and_its_path_runs_through_both(window_world: World) -> None:
    start, goal = window_world.world_map.start_enu_m, window_world.world_map.goal_enu_m
    result = solve(window_world, start, goal, small("best", window_world), seed=1)
    from_start, from_goal = result.trees
    np.testing.assert_array_equal(from_start.pos_enu_m[0], start)
    np.testing.assert_array_equal(from_goal.pos_enu_m[0], goal)
    assert from_start.size > 1 and from_goal.size > 1
    nodes = [tree.pos_enu_m[: tree.size] for tree in result.trees]
    owners = [[bool(np.all(tree == vertex, axis=1).any()) for tree in nodes] for vertex in result.path_enu_m]
    assert all(any(owner) for owner in owners)
    # The path leaves the start's tree once and stays on the goal's from there.
    on_goal_tree = [owner[1] and not owner[0] for owner in owners]
    assert on_goal_tree == sorted(on_goal_tree)


def test_enclosed_goal_gives_no_path_and_the_closest_approach() -> None:
    walls = [((4, 0, 0), (4.2, 10, 5)), ((4, 0, 0), (10, 0.2, 5)), ((4, 9.8, 0), (10, 10, 5))]
    world_map = WorldMap(
        boundary=Box(np.zeros(3), np.array([10.0, 10.0, 5.0])),
        blocks=tuple(
            Block(Box(np.array(lo, float), np.array(hi, float)), (255, 0, 0), i + 1) for i, (lo, hi) in enumerate(walls)
        ),
    )
    world = World(world_map, margin_m=0.2)
    config = dataclasses.replace(PlannerConfig.paper(6.0), max_iterations=300)
    result = solve(world, (2.0, 5.0, 2.5), (8.0, 5.0, 2.5), config, seed=0)
    assert result.path_enu_m is None and math.isinf(result.cost_m)
    assert 3.0 < result.closest_approach_m < 6.0  # the wall at x = 4 inflated to 4.7 keeps it 3.3 m or more away
    both = solve(world, (2.0, 5.0, 2.5), (8.0, 5.0, 2.5), dataclasses.replace(config, bidirectional=True), seed=0)
    assert both.path_enu_m is None
    assert 0.9 < both.closest_approach_m < 6.0  # the trees stay either side of the inflated wall, 0.9 m thick


def test_informed_samples_lie_where_a_shorter_path_can_pass(window_world: World) -> None:
    start, goal = window_world.world_map.start_enu_m, window_world.world_map.goal_enu_m
    config = dataclasses.replace(small("best", window_world), goal_bias=0.0)
    sampler = GoalBiasedSampler(
        config,
        StateValidityChecker(window_world),
        start,
        goal,
        (window_world.free_min_m, window_world.free_max_m),
        np.random.default_rng(0),
    )
    best_m = 1.1 * float(np.linalg.norm(goal - start))
    sampler.set_best_cost(best_m)
    samples = np.array([sampler.sample() for _ in range(500)])
    assert window_world.points_free(samples).all()
    through_m = np.linalg.norm(samples - start, axis=1) + np.linalg.norm(samples - goal, axis=1)
    assert through_m.max() <= best_m


def test_bridge_points_a_round_finds_beyond_a_batchs_share_serve_the_next_batches() -> None:
    world = World(load_map(SHIPPED_MAPS_DIR / "zigzag.txt"), margin_m=0.5)
    config = dataclasses.replace(small("best", world), goal_bias=0.0, bridge_after_samples=0)
    sampler = GoalBiasedSampler(config, StateValidityChecker(world), world.world_map.start_enu_m,
                                world.world_map.goal_enu_m, (world.free_min_m, world.free_max_m),
                                np.random.default_rng(0))
    found_per_round: list[int] = []
    one_round = sampler._bridge_points

    def counted(most: int) -> np.ndarray:
        found = one_round(most)
        found_per_round.append(len(found))
        return found

    sampler._bridge_points = counted  # type: ignore[method-assign]
    batches = 20
    samples = np.array([sampler.sample() for _ in range(batches * config.sample_batch)])
    assert world.points_free(samples).all()
    share = round(config.sample_batch * config.bridge_fraction)
    assert sum(found_per_round) - len(sampler._bridge_spare) == batches * share
    assert len(found_per_round) < batches


def test_path_length_of_a_polyline() -> None:
    assert path_length_m(np.array([[0, 0, 0], [3, 4, 0], [3, 4, 2.0]])) == pytest.approx(7.0)


def test_best_grows_bigger_trees_when_the_first_find_no_path() -> None:
    """The slot map at 100 iterations: `paper` gives up; `best` (seed 5) regrows with 200, then 400, and solves
    it, deterministically."""
    slot = load_map(SHIPPED_MAPS_DIR / "slot.txt")
    with pytest.raises(UserError, match="no path from start to goal within 100 iterations"):
        plan_flight(slot, slot.start_enu_m, slot.goal_enu_m, PlanOptions(planner="paper", seed=5, max_iterations=100))
    plans = [
        plan_flight(slot, slot.start_enu_m, slot.goal_enu_m, PlanOptions(planner="best", seed=5, max_iterations=100))
        for _ in range(2)
    ]
    assert plans[0].stats.iterations == 400
    np.testing.assert_array_equal(plans[0].raw_path_enu_m, plans[1].raw_path_enu_m)


def test_connect_chains_steps_up_to_the_first_obstacle() -> None:
    """RRT-Connect's greedy step: nodes a step apart along the line, each edge free, stopping before the wall."""
    wall = WorldMap(
        boundary=Box(np.zeros(3), np.array([20.0, 10.0, 5.0])),
        blocks=(Block(Box(np.array([10.0, 0.0, 0.0]), np.array([10.5, 10.0, 5.0])), (255, 0, 0), 1),),
    )
    world = World(wall, margin_m=0.2)
    # Capacity 5 nodes: the chain grows the tree past it.
    config = dataclasses.replace(PlannerConfig.best(16.0), max_iterations=4)
    start, goal = np.array([2.0, 5.0, 2.5]), np.array([18.0, 5.0, 2.5])
    run = _Run(config, StateValidityChecker(world), MotionValidator(world), start, goal)
    tip = run._chain(run.trees[0], goal, iteration=1)
    tree = run.trees[0]
    assert tip == tree.size - 1 and tree.size > 5
    nodes = tree.pos_enu_m[: tree.size]
    steps_m = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    assert np.all(steps_m <= config.step_m + 1e-9)
    assert world.segments_free(nodes[:-1], nodes[1:]).all()
    assert nodes[-1][0] < 10.0 - world.inflation_m[0] and nodes[-1][0] > 10.0 - world.inflation_m[0] - config.step_m
    np.testing.assert_allclose(tree.cost_m[: tree.size], np.concatenate([[0.0], np.cumsum(steps_m)]))


def test_best_trees_costs_are_the_lengths_along_the_parents(window_world: World) -> None:
    """Chains from the connect phase, then choose-parent and rewiring: every cost-to-come stays exact."""
    start, goal = window_world.world_map.start_enu_m, window_world.world_map.goal_enu_m
    result = solve(window_world, start, goal, small("best", window_world, 1500), seed=3)
    for tree in result.trees:
        children = np.arange(1, tree.size)
        edge_m = np.linalg.norm(tree.pos_enu_m[children] - tree.pos_enu_m[tree.parent[children]], axis=1)
        np.testing.assert_allclose(tree.cost_m[children], tree.cost_m[tree.parent[children]] + edge_m, atol=1e-9)


def test_connect_reaches_a_first_solution_in_fewer_iterations_in_the_open() -> None:
    """The open map: the greedy start solves within a few iterations where RRT* steps need many more."""
    world_map = load_map(SHIPPED_MAPS_DIR / "open.txt")
    world = World(world_map, margin_m=0.5)
    start, goal = world_map.start_enu_m, world_map.goal_enu_m
    firsts = {}
    for connect in (True, False):
        config = dataclasses.replace(small("best", world, 800), converge_iterations=0, greedy_start_iterations=0,
                                     connect_iterations=32 if connect else 0)
        firsts[connect] = [solve(world, start, goal, config, seed).first_solution_iteration for seed in range(3)]
    assert max(firsts[True]) * 4 < min(firsts[False])


def test_the_greedy_start_gives_the_first_solution_and_rrt_star_only_shortens_it() -> None:
    """The zigzag's narrow gaps: RRT-Connect alone finds the first path; RRT* then starts on trees of its own (their
    roots are start and goal) and the result keeps the greedy path until RRT* finds a shorter one."""
    world = World(load_map(SHIPPED_MAPS_DIR / "zigzag.txt"), margin_m=0.5)
    start, goal = world.world_map.start_enu_m, world.world_map.goal_enu_m
    config = dataclasses.replace(small("best", world, 2500), converge_iterations=0)
    for seed in range(3):
        result = solve(world, start, goal, config, seed)
        first = result.cost_history[0]
        assert result.first_solution_iteration == first.iteration <= config.greedy_start_iterations
        assert [s.cost_m for s in result.cost_history] == sorted({s.cost_m for s in result.cost_history}, reverse=True)
        assert result.cost_m == pytest.approx(result.cost_history[-1].cost_m) and result.cost_m <= first.cost_m
        assert world.segments_free(result.path_enu_m[:-1], result.path_enu_m[1:]).all()
        assert result.iterations == config.max_iterations
        # RRT*'s trees began after the greedy start, and their events count the solve's iterations.
        assert min(event.iteration for tree in result.trees for event in tree.events) > first.iteration


def test_the_greedy_start_shares_the_iteration_count() -> None:
    world = World(load_map(SHIPPED_MAPS_DIR / "zigzag.txt"), margin_m=0.5)
    start, goal = world.world_map.start_enu_m, world.world_map.goal_enu_m
    result = solve(world, start, goal, dataclasses.replace(small("best", world, 40), converge_iterations=0), seed=0)
    assert result.iterations == 40 and result.path_enu_m is None
