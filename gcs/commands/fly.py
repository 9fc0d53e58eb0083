"""`treehop-gcs fly`: plan, upload, fly and watch; the run folder with both sides' logs and summary.json."""

import argparse
import contextlib
import dataclasses
import pathlib
import sys
import time
import uuid

import numpy as np

from gcs.commands.plan import add_plan_arguments, endpoints_from_args, plan_options_from_args
from gcs.flight.flight_link import FlightError, FlightLink
from gcs.flight.landing_guard import FlightInterrupted, InterruptLanding, land_on_interrupt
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
from sim.mavlink import px4_ports
from sim.mavlink.signing_key import read_key_file
from sim.world import World, load_map

QGC_LISTEN_URL = "udpin:0.0.0.0:14550"
HEARTBEAT_TIMEOUT_S = 15.0
EXIT_INTERRUPTED = 130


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
    parser.add_argument("--signing-key", type=pathlib.Path, metavar="FILE",
                        help="sign every message with this key (treehop-gcs keygen); a spawned autopilot gets it too")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    wall_start_s = time.monotonic()
    world_map = load_map(args.map)
    options = plan_options_from_args(args)
    start_enu_m, goal_enu_m = endpoints_from_args(args, world_map)
    world = World(world_map, margin_m=options.margin_m)
    signing_key = read_key_file(args.signing_key) if args.signing_key is not None else None
    run_dir = args.run_dir or pathlib.Path("runs") / f"{args.map.stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir.mkdir(parents=True, exist_ok=True)
    recording_id = str(uuid.uuid4())
    with contextlib.ExitStack() as cleanup:
        autopilot = None
        if args.spawn_autopilot:
            autopilot = SpawnedAutopilot(AutopilotLaunch(args.map, tuple(float(v) for v in start_enu_m), args.instance,
                                                         args.speedup, run_dir, recording_id, args.signing_key))
            cleanup.callback(autopilot.stop)
        api_url = f"udpin:127.0.0.1:{px4_ports(args.instance).api_remote}"
        url = args.connect or (api_url if autopilot else QGC_LISTEN_URL)
        # A spawned autopilot writes flight.tlog itself; for any other vehicle the ground station does.
        tlog = None if autopilot else cleanup.enter_context((run_dir / "flight.tlog").open("wb"))
        connection = GcsConnection(url, tlog, signing_key)
        cleanup.callback(connection.close)
        record = FlightRecord()
        link = FlightLink(connection, observers=(record.observe,))
        _connect(link, url, start_enu_m, autopilot)
        rec = open_recording(run_dir / "gcs.rrd", recording_id, viewer=args.viewer)
        cleanup.callback(rec.disconnect)
        plan = plan_flight(world_map, start_enu_m, goal_enu_m, dataclasses.replace(options, home=_map_origin(link)))
        write_plan_files(plan, run_dir)
        log_plan(rec, world_map, world, plan)
        print(f"planned {len(plan.mission_items)} mission items, {plan.stats.trajectory_length_m:.2f} m, "
              f"{plan.stats.duration_s:.1f} s; flying in {args.mode} mode")
        flight_log = FlightLog(rec, record, plan.trajectory.pos_enu_m, goal_enu_m)
        link.tickers.append(flight_log.tick)
        landing = InterruptLanding(world, plan.trajectory.pos_enu_m, LocalProjection(*plan.options.home))
        failure, interrupted = _fly(link, FlightInputs(plan.mission_items, plan.trajectory, plan.home_enu_m,
                                                       plan.goal_enu_m, args.mode), record, landing)
        flight_log.flush()
        summary = summarize(record, FlightFacts(str(args.map), start_enu_m, goal_enu_m, options.seed, args.mode,
                                                args.speedup, plan.trajectory.pos_enu_m, len(link.view.crash_reports),
                                                time.monotonic() - wall_start_s), world)
        summary.write(run_dir / "summary.json")
        print(summary.table())
        print(f"run folder: {run_dir}\nopen the recording: rerun {run_dir}/*.rrd")
    if failure:
        print(f"treehop-gcs: flight failed: {failure}", file=sys.stderr)
        return EXIT_INTERRUPTED if interrupted else 1
    return 0 if summary.reached_goal else 1


def _fly(link: FlightLink, inputs: FlightInputs, record: FlightRecord, landing: InterruptLanding) -> tuple[str | None, bool]:
    """Fly; (the reason it failed or None, whether the user interrupted it)."""
    status = StatusLine()
    try:
        with land_on_interrupt(link, status, landing):
            FlightProcedure(link, inputs, record, status).run()
    except (FlightError, FlightInterrupted) as error:
        status.event(f"flight failed: {error}")
        return str(error), isinstance(error, FlightInterrupted)
    return None, False


def _connect(link: FlightLink, url: str, start_enu_m: np.ndarray, autopilot: SpawnedAutopilot | None) -> None:
    """A heartbeat, then health, home and a position below the start; a user's problem if they never come."""
    _wait_for_vehicle(link, url, autopilot)
    try:
        wait_until_ready(link, start_enu_m)
    except FlightError as error:
        raise UserError(f"the vehicle on {url} is not ready to fly: {error}") from None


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
