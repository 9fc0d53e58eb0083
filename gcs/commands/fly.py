"""`treehop-gcs fly`: plan, upload, fly and watch; the run folder with both sides' logs and summary.json."""

import argparse
import dataclasses
import pathlib
import time
import uuid

import numpy as np

from gcs.commands.plan import add_plan_arguments, endpoints_from_args, plan_options_from_args
from gcs.flight.flight_link import FlightError, FlightLink
from gcs.flight.landing_guard import land_on_interrupt
from gcs.flight.procedure import FlightInputs, FlightProcedure, wait_until_ready
from gcs.flight.recorder import FlightRecord
from gcs.flight.recording import open_recording
from gcs.flight.spawn import AutopilotLaunch, SpawnedAutopilot
from gcs.flight.status_line import StatusLine
from gcs.flight.summary import FlightFacts, summarize
from gcs.link.connection import GcsConnection
from gcs.planning import plan_flight
from gcs.plan_files import write_plan_files
from gcs.rerun_flight import FlightLog
from gcs.rerun_plan import log_plan
from sim.errors import UserError
from sim.geodesy import LocalProjection
from sim.world import World, load_map

QGC_LISTEN_URL = "udpin:0.0.0.0:14550"
API_PORT_BASE = 14540
HEARTBEAT_TIMEOUT_S = 15.0


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "fly", help="plan a map's flight and fly it on a MAVLink autopilot",
        description="Plan from the map's start to its goal, upload the trajectory as a mission (or stream it in "
                    "OFFBOARD), fly it, land at the goal, and write the run folder.")
    parser.add_argument("map", type=pathlib.Path, help="map file (course format)")
    add_plan_arguments(parser)
    parser.add_argument("--connect", metavar="URL",
                        help=f"pymavlink URL of the vehicle (default {QGC_LISTEN_URL}, or the spawned autopilot's API port)")
    parser.add_argument("--spawn-autopilot", action="store_true", help="start treehop-autopilot for this flight")
    parser.add_argument("--instance", type=int, default=0, help="autopilot instance (PX4 SITL numbering; default 0)")
    parser.add_argument("--speedup", type=float, default=1.0, help="simulation speed factor of a spawned autopilot")
    parser.add_argument("--mode", choices=("mission", "offboard"), default="mission")
    parser.add_argument("--run-dir", type=pathlib.Path, help="run folder (default runs/<map>-<time>)")
    parser.add_argument("--viewer", action="store_true", help="also stream to a live Rerun viewer")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    wall_start_s = time.monotonic()
    world_map = load_map(args.map)
    options = plan_options_from_args(args)
    start_enu_m, goal_enu_m = endpoints_from_args(args, world_map)
    world = World(world_map, margin_m=options.margin_m)
    run_dir = args.run_dir or pathlib.Path("runs") / f"{args.map.stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir.mkdir(parents=True, exist_ok=True)
    recording_id = str(uuid.uuid4())
    autopilot = None
    if args.spawn_autopilot:
        launch = AutopilotLaunch(args.map, tuple(float(v) for v in start_enu_m), args.instance, args.speedup,
                                 run_dir, recording_id)
        autopilot = SpawnedAutopilot(launch)
    url = args.connect or (f"udpin:127.0.0.1:{API_PORT_BASE + args.instance}" if autopilot else QGC_LISTEN_URL)
    tlog = None if autopilot else (run_dir / "flight.tlog").open("wb")  # a spawned autopilot writes its own
    try:
        connection = GcsConnection(url, tlog)
        record = FlightRecord()
        link = FlightLink(connection, observers=(record.observe,))
        _wait_for_vehicle(link, url, autopilot)
        wait_until_ready(link, start_enu_m)
        rec = open_recording(run_dir / "gcs.rrd", recording_id, viewer=args.viewer)
        origin = _map_origin(link)
        plan = plan_flight(world_map, start_enu_m, goal_enu_m, dataclasses.replace(options, home=origin))
        write_plan_files(plan, run_dir)
        log_plan(rec, world_map, world, plan)
        print(f"planned {len(plan.mission_items)} mission items, {plan.stats.trajectory_length_m:.2f} m, "
              f"{plan.stats.duration_s:.1f} s; flying in {args.mode} mode")
        traj = plan.trajectory
        inputs = FlightInputs(plan.mission_items, traj, plan.home_enu_m, plan.goal_enu_m, args.mode)
        flight_log = FlightLog(rec, record, traj.pos_enu_m, goal_enu_m)
        link.tickers.append(flight_log.tick)
        status = StatusLine()
        failure = None
        try:
            with land_on_interrupt(link, status):
                FlightProcedure(link, inputs, record, status).run()
        except FlightError as error:
            failure = str(error)
            status.event(f"flight failed: {failure}")
        flight_log.flush()
        summary = summarize(record, FlightFacts(str(args.map), start_enu_m, goal_enu_m, options.seed, args.mode,
                                                args.speedup, traj.pos_enu_m, len(link.view.crash_reports),
                                                time.monotonic() - wall_start_s), world)
        summary.write(run_dir / "summary.json")
        rec.disconnect()
        print(summary.table())
        print(f"run folder: {run_dir}\nopen the recording: rerun {run_dir}/*.rrd")
        if failure:
            print(f"treehop-gcs: flight failed: {failure}", file=__import__("sys").stderr)
            return 1
        return 0 if summary.reached_goal else 1
    finally:
        if autopilot is not None:
            autopilot.stop()
        if tlog is not None:
            tlog.close()


def _wait_for_vehicle(link: FlightLink, url: str, autopilot: SpawnedAutopilot | None) -> None:
    deadline_s = time.monotonic() + HEARTBEAT_TIMEOUT_S
    while link.view.system_id is None:
        if autopilot is not None:
            autopilot.check_alive()
        if time.monotonic() > deadline_s:
            raise UserError(f"no vehicle heartbeat on {url} within {HEARTBEAT_TIMEOUT_S:.0f} s: start treehop-autopilot "
                            f"(or use --spawn-autopilot), or point --connect at it")
        link.pump(0.1)


def _map_origin(link: FlightLink) -> tuple[float, float, float]:
    """The geodetic position of the map's ENU origin, from HOME_POSITION (home's geodetic and local position)."""
    home = link.view.home
    north_m, east_m, down_m = home.pos_ned_m
    return LocalProjection(home.lat_deg, home.lon_deg, home.alt_amsl_m).to_global(-north_m, -east_m, -down_m)
