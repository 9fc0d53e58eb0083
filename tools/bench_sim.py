"""Benchmark the simulated vehicle: closed-loop speed and trajectory tracking.

    python tools/bench_sim.py [--quick] [--map maps/forest.txt] [--seed N] [--baseline DIR]

(1) Real-time factor of physics + the full cascade, free-running on one core, for each vehicle
preset: a figure-eight flown with setpoints refreshed at 100 Hz (as the mission executive
does), best of three runs, with the time split into physics and control. The machine may be
shared: cpu_real_time_factor counts only this process's CPU time.
(2) Tracking: RMS and maximum position error for each vehicle and gain preset on the analytic
figure-eight and climbing helix (2 m/s, 1 m/s^2), and on a planner trajectory through the map
(when gcs.planning is importable), flown inside that map with crash detection on.
Targets: >= 50x real time; RMS <= 0.10 m and max <= 0.30 m.
(3) The world pushes back: the figure-eight and the helix flown on the estimator, with sensor
noise on, in wind of 0, 3 and 6 m/s from the west with 1 m/s of turbulence, for both presets:
truth-based tracking error and the estimator's position error (RMS, max). Targets on the tello
at 3 m/s: tracking RMS <= 0.15 m and max <= 0.40 m; estimator RMS <= 0.3 m. The speed case is
timed again with wind, sensors and the estimator in the loop: it may lose at most 20% of the
real-time factor on CPU time. The issue that set that target measured "today's" factor, the loop
as it was when it was filed (commit e578fc8, before the wind); `--baseline DIR` times the speed case
of another checkout (`git worktree add ../filed e578fc8`) between this tree's two runs and reports
the loss against it too (`cpu_real_time_factor_loss_vs_baseline`). The loss against this tree's own
bare loop is stricter: that loop has been made faster since.

Prints a table, then one JSON line.
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"

import argparse
import json
import pathlib
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from autopilot.flight_control import FlightControl  # noqa: E402
from autopilot.params import ParamStore  # noqa: E402
from autopilot.params.tables.control import GAIN_PRESET_PAPER, GAIN_PRESET_PARAMS  # noqa: E402
from sim.quadrotor import PHYSICS_DT_US, PHYSICS_RATE_HZ, QuadrotorSim, load_vehicle  # noqa: E402
from sim.world import World, load_map  # noqa: E402
from tools.closed_loop import SampledReference, climbing_helix, figure_eight, track  # noqa: E402
from tools.world_in_the_loop import WorldInTheLoop  # noqa: E402

GAIN_PRESETS = {"tuned": GAIN_PRESET_PARAMS, "paper": GAIN_PRESET_PAPER}
SETPOINT_PERIOD_US = 10_000
RTF_TARGET = 50.0
RMS_TARGET_M, MAX_TARGET_M = 0.10, 0.30
WIND_SPEEDS_MPS = (0.0, 3.0, 6.0)
WIND_FROM_DEG = 270.0
TURBULENCE_MPS = 1.0
WIND_RMS_TARGET_M, WIND_MAX_TARGET_M, ESTIMATE_RMS_TARGET_M = 0.15, 0.40, 0.3
RTF_LOSS_TARGET = 0.20


def speed_case(preset: str, sim_seconds: float, repeats: int, seed: int | None = None) -> dict:
    """Time physics + cascade over a figure-eight; the best of `repeats` runs, split physics / control.

    With a seed, wind (3 m/s, turbulence), noisy sensors and the estimator are in the loop too
    (counted as control time)."""
    vehicle = load_vehicle(preset)
    reference = figure_eight()
    steps = round(sim_seconds * PHYSICS_RATE_HZ)
    best = None
    for _ in range(repeats):
        sim = QuadrotorSim(vehicle, None, reference.setpoint(0.0).pos_ned_m)
        control = FlightControl(ParamStore.default(vehicle), vehicle)
        observer = None if seed is None else WorldInTheLoop(vehicle, reference.setpoint(0.0).pos_ned_m, seed,
                                                            3.0, WIND_FROM_DEG, TURBULENCE_MPS)
        dt_s = PHYSICS_DT_US * 1e-6
        control_s = physics_s = 0.0
        setpoint = reference.setpoint(0.0)
        clock = time.perf_counter
        began, began_cpu = clock(), time.process_time()
        for _ in range(steps):
            now_us = sim.time_us
            if now_us % SETPOINT_PERIOD_US == 0:
                setpoint = reference.setpoint(now_us * 1e-6)
            t0 = clock()
            cmd = control.update(sim.state if observer is None else observer.observe(sim), setpoint, now_us)
            t1 = clock()
            sim.step(cmd, dt_s)
            t2 = clock()
            control_s += t1 - t0
            physics_s += t2 - t1
        wall_s, cpu_s = clock() - began, time.process_time() - began_cpu
        if best is None or wall_s < best[0]:
            best = (wall_s, cpu_s, control_s, physics_s)
    wall_s, cpu_s, control_s, physics_s = best
    name = f"speed/{preset}" if seed is None else f"speed/{preset}/estimator"
    return {"case": name, "real_time_factor": round(sim_seconds / wall_s, 1),
            "cpu_real_time_factor": round(sim_seconds / cpu_s, 1),
            "us_per_step": round(wall_s / steps * 1e6, 2), "control_us_per_step": round(control_s / steps * 1e6, 2),
            "physics_us_per_step": round(physics_s / steps * 1e6, 2), "tracking_rms_m": None, "tracking_max_m": None}


def baseline_speed(tree: pathlib.Path, preset: str, sim_seconds: float, repeats: int) -> float:
    """The bare speed case's real-time factor on CPU time in the checkout `tree`, run by its own bench."""
    code = ("import json, sys; sys.path.insert(0, '.'); from tools.bench_sim import speed_case; "
            f"print(json.dumps(speed_case({preset!r}, {sim_seconds!r}, {repeats!r})))")
    done = subprocess.run([sys.executable, "-c", code], cwd=tree, capture_output=True, text=True, check=True)
    return float(json.loads(done.stdout.strip().splitlines()[-1])["cpu_real_time_factor"])


def tracking_case(name: str, reference, preset: str, gains: str, world: World | None) -> dict:
    vehicle = load_vehicle(preset)
    store = ParamStore.default(vehicle)
    store.set("TH_GAIN_PRESET", GAIN_PRESETS[gains])
    began = time.perf_counter()
    result = track(reference, vehicle, store, world)
    wall_s = time.perf_counter() - began
    case = {"case": f"track/{preset}/{gains}/{name}",
            "real_time_factor": round(result.steps / PHYSICS_RATE_HZ / wall_s, 1),
            "tracking_rms_m": round(result.rms_error_m, 4), "tracking_max_m": round(result.max_error_m, 4),
            "crash": result.crash.what if result.crash else None}
    if world is not None:
        case["min_clearance_m"] = round(result.min_clearance_m, 3)
    return case


def world_case(name: str, reference, preset: str, wind_mps: float, seed: int) -> dict:
    """Fly the reference on the estimator in wind with noisy sensors; the true tracking and the estimate's errors."""
    vehicle = load_vehicle(preset)
    observer = WorldInTheLoop(vehicle, reference.setpoint(0.0).pos_ned_m, seed, wind_mps, WIND_FROM_DEG,
                              TURBULENCE_MPS)
    began = time.perf_counter()
    result = track(reference, vehicle, ParamStore.default(vehicle), None, observer=observer)
    wall_s = time.perf_counter() - began
    status = observer.estimation.status()
    return {"case": f"world/{preset}/wind{wind_mps:g}/{name}",
            "real_time_factor": round(result.steps / PHYSICS_RATE_HZ / wall_s, 1),
            "tracking_rms_m": round(result.rms_error_m, 4), "tracking_max_m": round(result.max_error_m, 4),
            "estimate_rms_m": round(observer.rms_error_m, 4), "estimate_max_m": round(observer.max_error_m, 4),
            "gps_rejected": status.gps_pos_rejected + status.gps_vel_rejected,
            "crash": result.crash.what if result.crash else None}


def planner_reference(map_path: pathlib.Path):
    """The planner's trajectory through the map's own start and goal, or None without gcs.planning."""
    try:
        from gcs.planning import plan_flight
    except ImportError:
        return None, None
    world_map = load_map(map_path)
    plan = plan_flight(world_map, world_map.start_enu_m, world_map.goal_enu_m)
    t = plan.trajectory
    return SampledReference(t.t_s, t.pos_enu_m, t.vel_enu_mps, t.acc_enu_mps2), World(world_map)


def print_table(cases: list[dict]) -> None:
    print(f"{'case':44} {'x real time':>11} {'us/step':>8} {'rms m':>7} {'max m':>7}  note")
    for c in cases:
        rms, worst = c["tracking_rms_m"], c["tracking_max_m"]
        note = c.get("crash") or ""
        if "control_us_per_step" in c:
            note = (f"control {c['control_us_per_step']} us + physics {c['physics_us_per_step']} us; "
                    f"{c['cpu_real_time_factor']}x on CPU time")
            if "cpu_real_time_factor_loss" in c:
                note += f" ({100 * c['cpu_real_time_factor_loss']:.0f}% less)"
            if "baseline_cpu_real_time_factor" in c:
                note += (f"; the baseline's bare loop {c['baseline_cpu_real_time_factor']}x, "
                         f"{100 * c['cpu_real_time_factor_loss_vs_baseline']:.0f}% less")
        if "min_clearance_m" in c:
            note = f"min clearance {c['min_clearance_m']} m {note}"
        if "estimate_rms_m" in c:
            note = f"estimate rms {c['estimate_rms_m']} m, max {c['estimate_max_m']} m {note}"
        print(f"{c['case']:44} {c['real_time_factor']:>11} {c.get('us_per_step', ''):>8} "
              f"{'' if rms is None else rms:>7} {'' if worst is None else worst:>7}  {note}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one speed run of 5 s simulated time per preset")
    parser.add_argument("--map", type=pathlib.Path,
                        default=pathlib.Path(__file__).resolve().parent.parent / "maps" / "forest.txt")
    parser.add_argument("--seed", type=int, default=1, help="seed of the wind and sensor noise")
    parser.add_argument("--baseline", type=pathlib.Path, metavar="DIR",
                        help="a checkout of another commit whose bare speed case to time and compare with")
    args = parser.parse_args()
    if args.baseline is not None and not (args.baseline / "tools" / "bench_sim.py").is_file():
        parser.error(f"--baseline {args.baseline}: no tools/bench_sim.py there; give a treehop checkout")
    sim_seconds, repeats = (5.0, 1) if args.quick else (20.0, 3)
    cases = []
    for preset in ("tello", "x500"):
        plain = speed_case(preset, sim_seconds, repeats)
        baseline = None if args.baseline is None else baseline_speed(args.baseline, preset, sim_seconds, repeats)
        loaded = speed_case(preset, sim_seconds, repeats, args.seed)
        loss = 1.0 - loaded["cpu_real_time_factor"] / plain["cpu_real_time_factor"]
        loaded["cpu_real_time_factor_loss"] = round(loss, 3)
        if baseline is not None:
            loaded["baseline_cpu_real_time_factor"] = baseline
            loaded["cpu_real_time_factor_loss_vs_baseline"] = round(1.0 - loaded["cpu_real_time_factor"] / baseline, 3)
        cases += [plain, loaded]
    references = {"figure_eight": figure_eight(), "climbing_helix": climbing_helix()}
    for preset in ("tello", "x500"):
        for gains in GAIN_PRESETS:
            if preset == "x500" and gains == "paper":
                continue  # the paper's gains are the tello's; the x500 has its own airframe rate gains
            cases += [tracking_case(name, ref, preset, gains, None) for name, ref in references.items()]
    for preset in ("tello", "x500"):
        for wind_mps in WIND_SPEEDS_MPS:
            cases += [world_case(name, ref, preset, wind_mps, args.seed) for name, ref in references.items()]
    planned, world = planner_reference(args.map)
    if planned is not None:
        cases += [tracking_case(f"planner:{args.map.stem}", planned, "tello", gains, world) for gains in GAIN_PRESETS]
    print_table(cases)
    print(json.dumps({"benchmark": "bench_sim", "physics_rate_hz": PHYSICS_RATE_HZ,
                      "targets": {"real_time_factor": RTF_TARGET, "tracking_rms_m": RMS_TARGET_M,
                                  "tracking_max_m": MAX_TARGET_M, "wind3_tracking_rms_m": WIND_RMS_TARGET_M,
                                  "wind3_tracking_max_m": WIND_MAX_TARGET_M, "estimate_rms_m": ESTIMATE_RMS_TARGET_M,
                                  "cpu_real_time_factor_loss": RTF_LOSS_TARGET}, "cases": cases}))


if __name__ == "__main__":
    main()
