"""OMPL's planners on treehop's validity rule, for tools/bench_planner.py (PyPI `ompl`, the `bench` extra).

States are checked with `World.point_free` and motions with the exact segment test `World.segment_free`,
the same rule and margin treehop's planner uses. Per run: the time to the first exact solution, the
length of the solution after the budget and of that path after OMPL's PathSimplifier (`simplifyMax`:
vertex reduction, shortcuts, B-spline smoothing, collapsing close vertices until nothing improves).
Runs happen in a forked worker: OMPL 2.0.1's AORRTC sometimes crashes the process (a segmentation fault
after "AOXRRTConnect: Failed to find any neighbours for a state"); such a run counts as a failure.
"""

import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from sim.world import World

PLANNERS = ("AORRTC", "BITstar", "RRTConnect", "RRTstar")
SLICE_S = 0.005  # RRTstar and BIT* add their solution to the problem only when solve() returns
FIRST_CAP_S = 5.0


def available() -> bool:
    """True when `ompl` imports; then its log is quietened and its generator seeded once, before any use."""
    try:
        from ompl import util as ou
    except ImportError:
        return False
    ou.setLogLevel(ou.LOG_ERROR)
    ou.RNG.setSeed(1)
    return True


def missing_planners() -> list[str]:
    """The planners of PLANNERS the installed OMPL's Python bindings lack."""
    from ompl import geometric as og

    return [name for name in PLANNERS if not hasattr(og, name)]


def runs(world: World, start, goal, planner_name: str, budget_s: float, count: int) -> list[dict]:
    """`count` runs of `run`, each in a forked worker; a worker that dies is a failed run (`crashed`)."""
    results: list[dict] = []
    pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork"))
    for _ in range(count):
        try:
            results.append(pool.submit(run, world, start, goal, planner_name, budget_s).result())
        except BrokenProcessPool:
            results.append({"ok": False, "crashed": True})
            pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork"))
    pool.shutdown()
    return results


def run(world: World, start, goal, planner_name: str, budget_s: float) -> dict:
    """One planner, two runs: until its first exact solution (`first_s`), then `budget_s` (lengths)."""
    first = _solve(world, start, goal, planner_name, until_first=True, budget_s=FIRST_CAP_S)
    full = _solve(world, start, goal, planner_name, until_first=False, budget_s=budget_s)
    if not (first["ok"] and full["ok"]):
        return {"ok": False}
    return {"ok": True, "first_s": first["elapsed_s"], "planning_s": full["elapsed_s"], "raw_m": full["raw_m"],
            "short_m": full["short_m"]}


def _solve(world: World, start, goal, planner_name: str, until_first: bool, budget_s: float) -> dict:
    from ompl import base as ob
    from ompl import geometric as og

    info, space, _validator = _space_information(world)  # the Python validator must outlive the solve
    problem = ob.ProblemDefinition(info)
    start_state, goal_state = space.allocState(), space.allocState()
    for axis in range(3):
        start_state[axis], goal_state[axis] = float(start[axis]), float(goal[axis])
    problem.setStartAndGoalStates(start_state, goal_state, 1e-9)
    problem.setOptimizationObjective(ob.PathLengthOptimizationObjective(info))
    planner = getattr(og, planner_name)(info)
    planner.setProblemDefinition(problem)
    planner.setup()
    began_s = time.perf_counter()
    if until_first:
        # Slices: planners that publish a solution as they find it (AORRTC, RRTConnect) stop at it through
        # the condition; the others keep their tree between calls and publish when a slice ends.
        while not problem.hasExactSolution() and time.perf_counter() - began_s < budget_s:
            slice_end_s = time.perf_counter() + SLICE_S
            planner.solve(ob.PlannerTerminationCondition(_stop_when(problem, slice_end_s)))
    else:
        planner.solve(budget_s)
    elapsed_s = time.perf_counter() - began_s
    if not problem.hasExactSolution():
        return {"ok": False}
    path = problem.getSolutionPath()
    raw_m = path.length()
    if not until_first:
        og.PathSimplifier(info).simplifyMax(path)
    return {"ok": True, "elapsed_s": elapsed_s, "raw_m": raw_m, "short_m": path.length()}


def _stop_when(problem, slice_end_s: float) -> Callable[[], bool]:
    return lambda: problem.hasExactSolution() or time.perf_counter() >= slice_end_s


def _space_information(world: World):
    from ompl import base as ob

    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for axis in range(3):
        bounds.setLow(axis, float(world.free_min_m[axis]))
        bounds.setHigh(axis, float(world.free_max_m[axis]))
    space.setBounds(bounds)
    info = ob.SpaceInformation(space)
    info.setStateValidityChecker(lambda state: world.point_free(np.array([state[0], state[1], state[2]])))

    class SegmentValidator(ob.MotionValidator):
        def checkMotion(self, a, b, *rest):  # noqa: N802 (OMPL's name)
            return world.segment_free(np.array([a[0], a[1], a[2]]), np.array([b[0], b[1], b[2]]))

    validator = SegmentValidator(info)
    info.setMotionValidator(validator)
    info.setup()
    return info, space, validator
