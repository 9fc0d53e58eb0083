"""One swept flight, in-process: the autopilot's own vehicle (autopilot/assembly.py) flown by the ground
station's own flight procedure (gcs/flight/) over a lockstep link, measured by the same summary as
`treehop-gcs fly` writes. A flight that fails (no path, a crash, a refusal) is a row that says why."""

from __future__ import annotations

import dataclasses
import io
import math
import pathlib
import time
import traceback

import numpy as np

from autopilot.assembly import assemble_vehicle, spawn_point
from autopilot.params import ParamStore
from autopilot.telemetry.streams import GCS_RATES_HZ, ONBOARD_RATES_HZ
from autopilot.vehicle import Vehicle
from gcs.commands.fly import map_origin
from gcs.flight.flight_link import FlightError, FlightLink
from gcs.flight.procedure import FlightInputs, FlightProcedure, wait_until_ready
from gcs.flight.recorder import FlightRecord
from gcs.flight.status_line import StatusLine
from gcs.flight.summary import FlightFacts, FlightSummary, summarize
from gcs.flight.truth import VehicleTruth
from gcs.planning import FlightPlan, PlanOptions, plan_flight
from sim.errors import UserError
from sim.frames import ned_to_enu
from sim.geodesy import DEFAULT_HOME, projection_placing
from sim.quadrotor import load_vehicle
from sim.world import World, WorldMap, load_map, resolve_endpoint
from sweep.job import FlightJob
from sweep.lockstep import LockstepConnection
from sweep.table import Row, failed_row, flight_row

SYSTEM_ID = 1  # instance 0: each flight is alone in its own process's world
HEARTBEAT_WAIT_S = 5.0
# The autopilot's retransmit window at --speedup max (3 wall seconds as if at 100x).
RETRANSMIT_WINDOW_US = 300_000_000
INTERNAL_ERROR = "internal error"


def run_flight(job: FlightJob) -> Row:
    """The flight's row of the results table; it never raises. What a flight can do wrong (no path, a crash, a
    refusal) is its failure; a defect in treehop is one too, starting INTERNAL_ERROR and naming the exception
    and where it was raised, so one bad flight costs its row, not the sweep (which says so and exits 1)."""
    try:
        return _fly(job)
    except Exception as error:  # a defect: the row carries it to the sweep's report
        frame = traceback.extract_tb(error.__traceback__)[-1]
        return failed_row(job, f"{INTERNAL_ERROR}: {type(error).__name__}: {error} "
                               f"({pathlib.Path(frame.filename).name}:{frame.lineno})")


def internal_errors(rows: list[Row]) -> list[int]:
    """The flights whose failure is a defect in treehop (INTERNAL_ERROR)."""
    return [int(str(row["flight"])) for row in rows if str(row["failure"]).startswith(INTERNAL_ERROR)]


def _fly(job: FlightJob) -> Row:
    wall_start_s = time.monotonic()
    world_map = load_map(job.map_path)
    start = resolve_endpoint(world_map, None, "start")
    goal = resolve_endpoint(world_map, None, "goal")
    connection = LockstepConnection(build_vehicle(job, world_map, start))
    record = FlightRecord()
    # In lockstep the vehicle's time is the flight's only clock: the waits, the streams' pacing and the
    # link's stall checks all run on it, so the same seed flies the same flight on any machine.
    link = FlightLink(connection, SYSTEM_ID, observers=(record.observe,),
                      wall_clock_s=lambda: connection.now_us * 1e-6)
    plan: FlightPlan | None = None
    try:
        if not link.wait_for_heartbeat(HEARTBEAT_WAIT_S):
            raise FlightError("no heartbeat from the in-process vehicle")
        wait_until_ready(link, start)
        options = PlanOptions(margin_m=job.margin_m, vmax_mps=job.vmax_mps, amax_mps2=job.amax_mps2,
                              planner=job.planner, seed=job.seed, max_iterations=job.iterations,
                              home=map_origin(link))
        plan = plan_flight(world_map, start, goal, options)
        inputs = FlightInputs(plan.mission_items, plan.trajectory, plan.home_enu_m, plan.goal_enu_m, job.mode)
        FlightProcedure(link, inputs, record, StatusLine(io.StringIO())).run()
        failure = ""
    except (FlightError, UserError) as error:
        failure = str(error)
    if plan is None:
        return failed_row(job, failure)
    truth = _truth(connection)
    facts = FlightFacts(job.map_label, start, goal, job.seed, job.mode, math.inf, plan.trajectory.pos_enu_m,
                        len(link.view.crash_reports), time.monotonic() - wall_start_s, end_wall_s=time.monotonic())
    summary: FlightSummary = summarize(record, facts, World(world_map, margin_m=job.margin_m), truth)
    return flight_row(job, dataclasses.asdict(summary), plan.stats.as_dict(), failure)


def build_vehicle(job: FlightJob, world_map: WorldMap, start_enu_m: np.ndarray) -> Vehicle:
    """The job's vehicle as treehop-autopilot would spawn it at the start: instance 0, PX4's home, the job's wind."""
    vehicle_params = load_vehicle(job.vehicle)
    spawn = spawn_point(world_map, vehicle_params, start_enu_m)
    store = ParamStore.default(vehicle_params)
    store.set_many({"SIM_WIND_SPD": job.wind.speed_mps, "SIM_WIND_DIR": job.wind.from_deg,
                    "SIM_WIND_TURB": job.wind.turbulence_mps, "MAV_SYS_ID": SYSTEM_ID})
    origin = projection_placing(spawn.ground_ned_m, DEFAULT_HOME)
    vehicle, _ = assemble_vehicle(spawn, store, origin, SYSTEM_ID, [GCS_RATES_HZ, ONBOARD_RATES_HZ], 0.0,
                                  RETRANSMIT_WINDOW_US, job.seed)
    return vehicle


def _truth(connection: LockstepConnection) -> VehicleTruth:
    estimation = connection.vehicle.estimation
    error = estimation.position_error
    return VehicleTruth(np.asarray(connection.truth_times_us, dtype=np.int64),
                        np.asarray(ned_to_enu(np.asarray(connection.truth_pos_ned_m, dtype=float)), dtype=float),
                        estimation.wind_setting.as_dict(), error.rms_m, error.max_m)
