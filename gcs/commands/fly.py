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
from gcs.flight.failover import Failover, VehicleFailoverError
from gcs.flight.flight_link import FlightError, FlightLink, LinkLostError
from gcs.flight.gcs_heartbeat import GcsHeartbeat
from gcs.flight.landing_guard import FlightInterruptedError, InterruptLanding, land_on_interrupt
from gcs.flight.link_loss import after_link_loss
from gcs.flight.lossy_link import LossyLink, Outage, outage_ticker
from gcs.flight.procedure import FlightInputs, FlightProcedure, wait_until_ready
from gcs.flight.recorder import FlightRecord
from gcs.flight.rerun_recording import open_recording
from gcs.flight.spawn import AutopilotLaunch, SpawnedAutopilot
from gcs.flight.status_line import StatusLine
from gcs.flight.summary import FlightFacts, summarize
from gcs.flight.truth import load_truth
from gcs.flight.viewer import LiveViewer
from gcs.link.connection import GcsConnection
from gcs.planning import plan_flight
from gcs.rerun_flight import FlightLog
from gcs.rerun_plan import log_plan
from gcs.run_folder import write_plan_files
from sim import vec3
from sim.clock import parse_speedup
from sim.environment import WindSetting, parse_wind
from sim.errors import UserError
from sim.geodesy import LocalProjection
from sim.mavlink import INSTANCE_MAX, px4_ports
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
                        help=f"pymavlink URL of the vehicle (default {QGC_LISTEN_URL}, "
                             "or the spawned autopilot's API port)")
    parser.add_argument("--spawn-autopilot", action="store_true", help="start treehop-autopilot for this flight")
    parser.add_argument("--instance", type=int, default=0,
                        help="autopilot instance (PX4 SITL numbering: system id instance + 1, its ports; default 0)")
    parser.add_argument("--sysid", type=int, metavar="ID",
                        help="system id of the vehicle to fly (default instance + 1); other systems are ignored")
    parser.add_argument("--speedup", type=parse_speedup, default=1.0,
                        help="simulation speed factor of a spawned autopilot, or max (as fast as the machine goes)")
    parser.add_argument("--mode", choices=("mission", "offboard"),
                        help="mission (default) or offboard; several vehicles fly offboard (timed trajectories)")
    parser.add_argument("--vehicles", type=int, default=1, metavar="N",
                        help="fly N vehicles at once, deconflicted in time, on a spawned autopilot hosting instances "
                             "I..I+N-1 (gcs/fleet/)")
    parser.add_argument("--wind", metavar="SPEED,DIR[,TURB]",
                        help="wind for a spawned autopilot: m/s, degrees it comes FROM, gust std m/s")
    parser.add_argument("--fail", action="append", default=[], metavar="UNIT:TYPE[:N]@S",
                        help="a failure for a spawned autopilot at a simulated time, e.g. gps:off@20 (repeatable)")
    parser.add_argument("--run-dir", type=pathlib.Path, help="run folder (default runs/<map>-<time>)")
    parser.add_argument("--viewer", action="store_true", help="also stream to a live Rerun viewer")
    parser.add_argument("--link-drop", type=float, metavar="PCT",
                        help="with --spawn-autopilot: a treehop-link relay losing PCT %% of datagrams each way")
    parser.add_argument("--link-jitter", type=float, metavar="MS", help="the relay's latency: 50 ms +- MS (default 0)")
    parser.add_argument("--link-seed", type=int, default=0, help="the relay's seed (default 0)")
    parser.add_argument("--link-outage", type=Outage.parse, metavar="AT,FOR",
                        help="the relay passes nothing for FOR s of simulated time, AT s after the flight began "
                             "following the plan (to see the vehicle's failsafes)")
    parser.add_argument("--signing-key", type=pathlib.Path, metavar="FILE",
                        help="sign every message with this key (treehop-gcs keygen); a spawned autopilot gets it too")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.vehicles != 1:
        from gcs.fleet.flight import run_fleet

        return run_fleet(args)
    args.mode = args.mode or "mission"
    wall_start_s = time.monotonic()
    system_id, wind = _vehicle_from_args(args)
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
        wants_relay = any(v is not None for v in (args.link_drop, args.link_jitter, args.link_outage))
        relay = _lossy_link(args, cleanup) if wants_relay else None
        if args.spawn_autopilot:
            autopilot = SpawnedAutopilot(AutopilotLaunch(args.map, vec3.as_vec3(start_enu_m), args.instance,
                                                         args.speedup, run_dir, recording_id, wind,
                                                         args.signing_key, tuple(args.fail)))
            cleanup.callback(autopilot.stop)
        api_url = f"udpin:127.0.0.1:{px4_ports(args.instance).api_remote}"
        url = args.connect or (relay.url if relay else api_url if autopilot else QGC_LISTEN_URL)
        # A spawned autopilot writes flight.tlog itself; for any other vehicle the ground station does.
        tlog = None if autopilot else cleanup.enter_context((run_dir / "flight.tlog").open("wb"))
        connection = GcsConnection(url, tlog, peer_system=system_id, signing_key=signing_key)
        cleanup.callback(connection.close)
        record = FlightRecord()
        link = FlightLink(connection, system_id, observers=(record.observe,))
        link.tickers.append(GcsHeartbeat(link.send, link.estimated_now_us).tick)
        _connect(link, url, start_enu_m, autopilot)
        if autopilot is not None:
            link.tickers.append(autopilot.check_running)
        rec = open_recording(run_dir / "gcs.rrd", recording_id, viewer=args.viewer)
        cleanup.callback(rec.disconnect)
        viewer = LiveViewer(run_dir / "viewer.log") if args.viewer else None
        plan = plan_flight(world_map, start_enu_m, goal_enu_m, dataclasses.replace(options, home=map_origin(link)))
        write_plan_files(plan, run_dir)
        log_plan(rec, world_map, world, plan)
        if viewer is not None:
            print(viewer.report(), file=sys.stdout if viewer.problem() is None else sys.stderr)
        print(f"planned {len(plan.mission_items)} mission items, {plan.stats.trajectory_length_m:.2f} m, "
              f"{plan.stats.duration_s:.1f} s; flying in {args.mode} mode")
        flight_log = FlightLog(rec, record, plan.trajectory.pos_enu_m, goal_enu_m)
        link.tickers.append(flight_log.tick)
        if relay is not None and args.link_outage is not None:
            link.tickers.append(outage_ticker(relay, args.link_outage, lambda: record.follow_start_us,
                                              lambda: link.view.time_us))
        landing = InterruptLanding(world, plan.trajectory.pos_enu_m, LocalProjection(*plan.options.home))
        failure, interrupted, failover = _fly(link, FlightInputs(plan.mission_items, plan.trajectory, plan.home_enu_m,
                                                       plan.goal_enu_m, args.mode), record, landing)
        flight_log.flush()
        if autopilot is not None:
            autopilot.stop()  # it writes its truth.csv and estimator.json as it exits
        truth = load_truth(run_dir) if autopilot is not None else None
        summary = summarize(record, FlightFacts(str(args.map), start_enu_m, goal_enu_m, options.seed, args.mode,
                                                args.speedup, plan.trajectory.pos_enu_m, len(link.view.crash_reports),
                                                time.monotonic() - wall_start_s, interrupted, link.wall_s(),
                                                tuple(link.view.events), failover.as_dict() if failover else None),
                            world, truth)
        summary.write(run_dir / "summary.json")
        print(summary.table())
        print(f"run folder: {run_dir}\nopen the recording: rerun {run_dir}/*.rrd")
    if failure:
        print(f"{args.prog}: error: flight failed: {failure}", file=sys.stderr)
        return EXIT_INTERRUPTED if interrupted else 1
    return 0 if summary.reached_goal else 1


def _vehicle_from_args(args: argparse.Namespace) -> tuple[int, WindSetting | None]:
    """The vehicle's system id and the wind to spawn it in; UserError for a flag the vehicle cannot take."""
    if not 0 <= args.instance <= INSTANCE_MAX:
        raise UserError(f"--instance {args.instance}: must be in [0, {INSTANCE_MAX}]")
    system_id = args.instance + 1 if args.sysid is None else args.sysid
    if not 1 <= system_id <= 254:
        raise UserError(f"--sysid {system_id}: a vehicle's MAVLink system id is 1 to 254")
    wind = None if args.wind is None else parse_wind(args.wind)
    if wind is not None and not args.spawn_autopilot:
        raise UserError("--wind sets a spawned autopilot's wind: add --spawn-autopilot "
                        "(or set SIM_WIND_* on the vehicle)")
    if args.fail and not args.spawn_autopilot:
        raise UserError("--fail injects failures into a spawned autopilot: add --spawn-autopilot "
                        "(or send MAV_CMD_INJECT_FAILURE to the vehicle)")
    return system_id, wind


def _fly(link: FlightLink, inputs: FlightInputs, record: FlightRecord,
         landing: InterruptLanding) -> tuple[str | None, bool, Failover | None]:
    """Fly; (the reason it failed or None, whether the user interrupted it, what the vehicle did on its own)."""
    status = StatusLine()
    link.on_note = status.event
    procedure = FlightProcedure(link, inputs, record, status)
    try:
        with land_on_interrupt(link, status, landing, record):
            try:
                procedure.run()
            except LinkLostError as lost:
                status.event(f"{lost}: waiting for it to come back")
                raise VehicleFailoverError(after_link_loss(link, procedure.watch_at_loss())) from None
    except VehicleFailoverError as error:
        status.event(f"flight failed: {error}")
        return str(error), False, error.failover
    except (FlightError, FlightInterruptedError) as error:
        status.event(f"flight failed: {error}")
        return str(error), isinstance(error, FlightInterruptedError), None
    return None, False, None


def _lossy_link(args: argparse.Namespace, cleanup: contextlib.ExitStack) -> LossyLink:
    if not args.spawn_autopilot or args.connect:
        raise UserError("--link-drop/--link-jitter/--link-outage put a relay before a spawned autopilot: "
                        "use --spawn-autopilot without --connect (or run treehop-link yourself)")
    relay = LossyLink(args.instance, args.link_drop or 0.0, args.link_jitter or 0.0, args.link_seed, args.speedup)
    print(f"link: {relay.describe} between the ground station and the autopilot", flush=True)
    cleanup.callback(lambda: print(f"link {relay.describe}: {relay.close()}", flush=True))
    return relay


def _connect(link: FlightLink, url: str, start_enu_m: np.ndarray, autopilot: SpawnedAutopilot | None) -> None:
    """Our autopilot ready, a heartbeat, then health, home and a position below the start; a user's problem if
    they never come. Each wait is announced once, as it starts."""
    if autopilot is not None:
        print("waiting for the spawned autopilot to open its ports", flush=True)
        autopilot.wait_ready()
    print(f"waiting for a heartbeat from system {link.view.wanted_system_id} on {url}", flush=True)
    _wait_for_vehicle(link, url, autopilot)
    print("waiting for the vehicle's health, home position and local position", flush=True)
    try:
        wait_until_ready(link, start_enu_m)
    except FlightError as error:
        raise UserError(f"the vehicle on {url} is not ready to fly: {error}") from None
    if autopilot is not None:
        autopilot.check_alive()  # the vehicle we hear is ours only while our autopilot runs


def _wait_for_vehicle(link: FlightLink, url: str, autopilot: SpawnedAutopilot | None) -> None:
    if not link.wait_for_heartbeat(HEARTBEAT_TIMEOUT_S, autopilot.check_alive if autopilot else lambda: None):
        view = link.view
        raise UserError(_no_vehicle(view.wanted_system_id, sorted(view.other_autopilots), url))


def _no_vehicle(system_id: int, others: list[int], url: str) -> str:
    if others:
        heard = ", ".join(f"system {s} (--instance {s - 1})" for s in others)
        return (f"no heartbeat from system {system_id} on {url} within {HEARTBEAT_TIMEOUT_S:.0f} s; heard the "
                f"autopilots of {heard}: choose one with --instance or --sysid")
    return (f"no heartbeat from system {system_id} on {url} within {HEARTBEAT_TIMEOUT_S:.0f} s: start "
            f"treehop-autopilot --instance {system_id - 1} (or use --spawn-autopilot), or point --connect at it")


def map_origin(link: FlightLink) -> tuple[float, float, float]:
    """The geodetic position of the map's ENU origin, from HOME_POSITION (home's geodetic and local position)."""
    home = link.view.home
    if home is None:
        raise FlightError("no HOME_POSITION from the vehicle: the map's origin is unknown")
    north_m, east_m, down_m = home.pos_ned_m
    return LocalProjection(home.lat_deg, home.lon_deg, home.alt_amsl_m).to_global(-north_m, -east_m, -down_m)
