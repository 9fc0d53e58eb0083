"""When the planner stops: by default once the best cost has converged (counted in iterations, so a seed
fixes the plan), else after the user's --iterations or --time-budget."""

import dataclasses
import time

import numpy as np
import pytest

from gcs.planner.config import PlannerConfig
from gcs.planner.rrt_star import RrtStar
from gcs.planner.validity import MotionValidator, StateValidityChecker
from gcs.planning import PlanOptions, plan_flight, planner_config
from sim.errors import UserError
from sim.world import World, load_map
from tests.conftest import SHIPPED_MAPS_DIR

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def window():
    return load_map(SHIPPED_MAPS_DIR / "window.txt")


def best_cost_at(history, iteration: int) -> float:
    return min(sample.cost_m for sample in history if sample.iteration <= iteration)


def test_best_stops_when_a_checkpoint_shows_under_half_a_percent_gain(window) -> None:
    world = World(window, margin_m=0.5)
    start, goal = window.start_enu_m, window.goal_enu_m
    # RRT*'s own stop: the greedy start's first solution would move where the checkpoints seem to count from.
    config = dataclasses.replace(PlannerConfig.best(float(np.linalg.norm(goal - start))), greedy_start_iterations=0)
    every = config.converge_iterations
    result = RrtStar(config, StateValidityChecker(world), MotionValidator(world), (world.free_min_m, world.free_max_m),
                     time.perf_counter).solve(start, goal, np.random.default_rng(4))
    assert result.path_enu_m is not None and result.iterations < config.max_iterations
    first = result.first_solution_iteration
    assert (result.iterations - first) % every == 0 and result.iterations - first >= every
    final_m = best_cost_at(result.cost_history, result.iterations)
    assert best_cost_at(result.cost_history, result.iterations - every) - final_m < config.converge_fraction * final_m
    # Every earlier checkpoint still gained more than that: the run stopped at the first converged one.
    for checkpoint in range(first + every, result.iterations, every):
        now_m = best_cost_at(result.cost_history, checkpoint)
        assert best_cost_at(result.cost_history, checkpoint - every) - now_m >= config.converge_fraction * now_m


def test_same_seed_same_converged_plan(window) -> None:
    plans = [plan_flight(window, window.start_enu_m, window.goal_enu_m, PlanOptions(seed=5)) for _ in range(2)]
    assert plans[0].stats.iterations == plans[1].stats.iterations < plans[0].config.max_iterations
    np.testing.assert_array_equal(plans[0].raw_path_enu_m, plans[1].raw_path_enu_m)
    np.testing.assert_array_equal(plans[0].short_path_enu_m, plans[1].short_path_enu_m)
    np.testing.assert_array_equal(plans[0].trajectory.pos_enu_m, plans[1].trajectory.pos_enu_m)


def test_iterations_and_time_budget_replace_the_convergence_stop(window) -> None:
    distance_m = float(np.linalg.norm(window.goal_enu_m - window.start_enu_m))
    assert planner_config(PlanOptions(), distance_m).converge_iterations > 0
    assert planner_config(PlanOptions(max_iterations=900), distance_m).converge_iterations == 0
    assert planner_config(PlanOptions(time_budget_s=0.5), distance_m).converge_iterations == 0
    assert planner_config(PlanOptions(planner="paper"), distance_m) == PlannerConfig.paper(distance_m)
    plan = plan_flight(window, window.start_enu_m, window.goal_enu_m, PlanOptions(seed=5, max_iterations=2600))
    assert plan.stats.iterations == 2600


def test_zero_iterations_is_a_user_error(window) -> None:
    with pytest.raises(UserError, match="--iterations 0 must be at least 1"):
        plan_flight(window, window.start_enu_m, window.goal_enu_m, PlanOptions(max_iterations=0))


def test_convergence_off_runs_the_whole_count(window) -> None:
    world = World(window, margin_m=0.5)
    start, goal = window.start_enu_m, window.goal_enu_m
    config = dataclasses.replace(PlannerConfig.best(float(np.linalg.norm(goal - start))), max_iterations=700,
                                 converge_iterations=0)
    result = RrtStar(config, StateValidityChecker(world), MotionValidator(world), (world.free_min_m, world.free_max_m),
                     time.perf_counter).solve(start, goal, np.random.default_rng(4))
    assert result.iterations == 700
