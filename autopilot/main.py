"""treehop-autopilot: a simulated PX4-style quadrotor served over MAVLink 2 / UDP, like PX4 SITL.

    treehop-autopilot [--map MAP] [--start X,Y,Z ...] [--yaw DEG] [--instance I] [--speedup N]
                      [--vehicle NAME] [--params FILE] [--home LAT,LON,ALT | --origin LAT,LON,ALT]
                      [--out udp:HOST:PORT ...] [--run-dir DIR] [--rerun-recording-id ID]
                      [--wind SPEED,DIR[,TURB]] [--seed N] [--signing-key FILE] [--state-dir DIR]
                      [--reset-params] [--fail UNIT:TYPE[:N]@S ...] [--vehicles N]

Instance I is system id I+1, component 1; the GCS link binds UDP 18570+I and sends to 14550, the API link binds
14580+I and sends to 14540+I; every link also answers whoever talks to it. Without --map the world is PX4 SITL's
open field around its home (sim.world.px4_field). The vehicle spawns landed on the surface below --start (ENU
metres, map frame), and that spot is the home: --home (default PX4 SITL's) unless --origin puts the map's ENU
origin at a geodetic point instead. With --run-dir, the flight is logged to DIR/flight.tlog (every MAVLink packet)
and DIR/autopilot.rrd (Rerun); without it nothing is written. --wind sets SIM_WIND_SPD, SIM_WIND_DIR and
SIM_WIND_TURB (m/s, degrees the wind comes from, m/s; PARAM_SET changes them in flight); --seed seeds the gusts and
the sensor noise (the same seed, the same run). At exit the run folder also gets truth.csv and estimator.json
(autopilot/run_report.py). Parameters, the mission and the signing timestamp live in the state folder (--state-dir,
default RUN_DIR/../state/instance-I, none without --run-dir); --reset-params starts from defaults and no mission.
--signing-key FILE (32 bytes, raw or hex) signs every frame sent and, with MAV_SIGN_CFG, requires signed frames
(autopilot/signing_gate.py). --fail gps:off@30 injects a failure at a simulated time (autopilot/failure/).
--vehicles N hosts instances I..I+N-1 in this one process, in one world on one simulated clock (autopilot/fleet.py):
each is PX4 SITL's instance with its own ports, system id, state folder (instance-J inside --state-dir) and run
folder (RUN_DIR/instance-J), spawned where sim/world/fleet.py says (--start once per vehicle, the map's
'# start K' lines, or a line from one start); two vehicles' boxes touching crash both.
SIGINT or SIGTERM stops it cleanly; a user error prints one line and exits with status 2.
"""

import os

os.environ["MAVLINK20"] = "1"  # before pymavlink is imported anywhere

import argparse
import select
import signal
import struct
import sys
import time
import traceback
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autopilot.assembly import spawn_point
from autopilot.failure.schedule import FAIL_SYNTAX
from autopilot.fleet import Fleet
from autopilot.hosted import HostedVehicle, Placement, default_state_dir, host_vehicle, open_rerun
from sim.clock import FreeRunningDriver, RealTimeDriver, SimClock, format_speedup, make_driver, parse_speedup
from sim.errors import AUTOPILOT_READY_PREFIX, UserError
from sim.geodesy import DEFAULT_HOME, LocalProjection, projection_placing
from sim.mavlink import INSTANCE_MAX
from sim.quadrotor import DEFAULT_PRESET, PHYSICS_DT_US, load_vehicle
from sim.world import World, load_map, px4_field
from sim.world.fleet import fleet_points

VEHICLES_MAX = 20


def _numbers(text: str, count: int, what: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != count:
        raise argparse.ArgumentTypeError(f"{what} must be {count} comma-separated numbers, got {text!r}")
    return values


def _udp_target(text: str) -> tuple[str, int]:
    scheme, _, rest = text.partition(":")
    host, _, port = rest.rpartition(":")
    if scheme != "udp" or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise argparse.ArgumentTypeError(f"--out {text!r}: expected udp:HOST:PORT, e.g. udp:127.0.0.1:14560")
    return host, int(port)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="treehop-autopilot", description=__doc__.split("\n\n")[0], allow_abbrev=False)
    p.add_argument("--map", type=Path, help="map file (course format, ENU metres); default: PX4 SITL's open field")
    p.add_argument("--start", type=lambda t: _numbers(t, 3, "--start"), action="append", default=[],
                   help="X,Y,Z ENU metres: the vehicle spawns landed below it (default: the map's '# start'); "
                        "with --vehicles, one per vehicle or one for a line")
    p.add_argument("--yaw", type=float, default=0.0, help="initial heading, degrees (0 = north, 90 = east)")
    p.add_argument("--instance", type=int, default=0, help="instance number I: system id I+1, ports from I")
    p.add_argument("--speedup", type=parse_speedup, default=1.0,
                   help="simulated seconds per wall second (1 = real time), or max: as fast as the machine goes")
    p.add_argument("--vehicle", default=DEFAULT_PRESET, help="vehicle preset name or preset file")
    p.add_argument("--params", type=Path, help="QGC .params file applied at start")
    place = p.add_mutually_exclusive_group()
    place.add_argument("--home", type=lambda t: _numbers(t, 3, "--home"), default=DEFAULT_HOME,
                       help="LAT,LON,ALT of the spot below the start (deg, deg, m AMSL); default PX4 SITL's home")
    place.add_argument("--origin", type=lambda t: _numbers(t, 3, "--origin"),
                       help="LAT,LON,ALT of the map's ENU origin instead (deg, deg, m AMSL)")
    p.add_argument("--out", type=_udp_target, action="append", default=[], help="extra udp:HOST:PORT to stream to")
    p.add_argument("--run-dir", type=Path, help="folder for flight.tlog and autopilot.rrd")
    p.add_argument("--rerun-recording-id", help="Rerun recording id to join (default: a fresh uuid)")
    p.add_argument("--wind", metavar="SPEED,DIR[,TURB]",
                   help="wind: m/s, degrees it comes FROM, gust std m/s (SIM_WIND_SPD, _DIR, _TURB); default calm")
    p.add_argument("--seed", type=int, default=0, help="seed of the gusts and the sensor noise (default 0)")
    p.add_argument("--signing-key", type=Path, metavar="FILE",
                   help="MAVLink 2 signing key (32 bytes, raw or 64 hex digits; `treehop-gcs keygen FILE`)")
    p.add_argument("--state-dir", type=Path, metavar="DIR",
                   help="where parameters, the mission and the signing state persist "
                        "(default: RUN_DIR/../state/instance-I; none without --run-dir)")
    p.add_argument("--reset-params", action="store_true",
                   help="start from default parameters and no mission, ignoring the stored ones")
    p.add_argument("--fail", action="append", default=[], help=f"inject a failure at a simulated time: {FAIL_SYNTAX}")
    p.add_argument("--vehicles", type=int, default=1, metavar="N",
                   help="host instances I..I+N-1 in one world on one clock (default 1)")
    args = p.parse_args(argv)
    if not 1 <= args.vehicles <= VEHICLES_MAX:
        p.error(f"--vehicles {args.vehicles}: must be in [1, {VEHICLES_MAX}]")
    if not 0 <= args.instance <= INSTANCE_MAX - args.vehicles + 1:
        p.error(f"--instance {args.instance}: must be in [0, {INSTANCE_MAX - args.vehicles + 1}] "
                f"(instances up to {INSTANCE_MAX} for {args.vehicles} vehicle(s))")
    return args


@dataclass
class Autopilot:
    """The running process: the hosted vehicles on one clock, and the lines that say so."""

    hosted: list[HostedVehicle]
    fleet: Fleet
    clock: SimClock
    driver: RealTimeDriver | FreeRunningDriver
    ready_lines: list[str]
    steps: int = 0

    def close(self) -> None:
        for hosted in self.hosted:
            hosted.close()


def build(args: argparse.Namespace) -> Autopilot:
    """Everything the loop needs; UserError for a bad map, start, vehicle, parameter file or port."""
    vehicle_params = load_vehicle(args.vehicle)
    world_map = px4_field() if args.map is None else load_map(args.map)
    if args.seed < 0:
        raise UserError(f"--seed {args.seed}: must be a whole number >= 0")
    box_world = World(world_map, margin_m=0.0, vehicle_half_extents_m=vehicle_params.box_half_extents_m)
    starts = fleet_points(box_world, [np.array(start) for start in args.start], args.vehicles, "start",
                          2.0 * float(np.linalg.norm(vehicle_params.box_half_extents_m)))
    spawns = [spawn_point(world_map, vehicle_params, start) for start in starts]
    origin = _placed(args, spawns[0].ground_ned_m)  # one map projection: every vehicle's home in one frame
    several = args.vehicles > 1
    recording_id = args.rerun_recording_id or str(uuid.uuid4())
    hosted: list[HostedVehicle] = []
    try:
        for k, spawn in enumerate(spawns):
            instance = args.instance + k
            run_dir = args.run_dir / f"instance-{instance}" if several and args.run_dir is not None else args.run_dir
            place = Placement(instance, spawn, origin, run_dir, default_state_dir(args, instance, several),
                              args.seed + k)
            hosted.append(host_vehicle(args, place))
            if run_dir is not None:
                open_rerun(hosted[-1], args, place, recording_id, f"-{instance}" if several else "")
    except BaseException:
        for done in hosted:
            done.close()
        raise
    ready = [_ready_line(args, h, spawn, world_map.name) for h, spawn in zip(hosted, spawns, strict=True)]
    fleet = Fleet([h.vehicle for h in hosted], [h.instance for h in hosted])
    return Autopilot(hosted, fleet, SimClock(), make_driver(args.speedup), ready)


def _ready_line(args: argparse.Namespace, hosted: HostedVehicle, spawn, map_name: str) -> str:
    x, y, _ = spawn.start_enu_m
    hz = spawn.vehicle_params.box_half_extents_m[2]
    ports = ", ".join(f"{link.name} link UDP {link.bind_port} -> {link.peers[0][1]}" for link in hosted.links)
    run_dir = hosted.run_dir if hosted.run_dir is not None else "(none)"
    return (f"{AUTOPILOT_READY_PREFIX} instance {hosted.instance}, system id {hosted.vehicle.system_id}, {ports}, map "
            f"{map_name}, spawned at ({x:.2f}, {y:.2f}, {-spawn.spawn_ned_m[2] - hz:.2f}) m ENU, speed-up "
            f"{format_speedup(args.speedup)}, run folder {run_dir}")


def _placed(args: argparse.Namespace, ground_ned_m: tuple[float, float, float]) -> LocalProjection:
    """The map's projection: its ground below the start at --home, or its ENU origin at --origin."""
    flag, point = ("--origin", args.origin) if args.origin is not None else ("--home", args.home)
    try:
        if args.origin is not None:
            return LocalProjection(*args.origin)
        return projection_placing(ground_ned_m, args.home)
    except ValueError as exc:
        given = ",".join(f"{v:g}" for v in point)
        raise UserError(f"{flag} {given}: {exc}: give LAT,LON,ALT in degrees and metres") from None


def run(ap: Autopilot, stop: list[bool]) -> None:
    """The main loop: one physics step of every vehicle, then wait for its wall time while serving the sockets."""
    owners = {link.socket: hosted for hosted in ap.hosted for link in hosted.links}
    sockets = list(owners)
    while not stop:
        now_us = ap.clock.now_us()
        ap.fleet.step(now_us)
        ap.steps += 1
        for hosted in ap.hosted:
            if hosted.state is not None:
                hosted.state.update()
            _log(hosted, now_us)
            _send(hosted, now_us)
        next_us = ap.clock.advance_us(PHYSICS_DT_US)
        # The sockets are served for as long as the next step is not due, and once more (at most 64 datagrams a
        # link: UdpLink.poll) when it is late: a flood delays the physics by one read at most, the kernel's
        # buffer holding the rest, while a mission transfer at 1x gets every exchange the step's wall time holds.
        while True:
            remaining_s = ap.driver.seconds_until(next_us)
            ready = select.select(sockets, [], [], max(0.0, remaining_s))[0]
            if ready:
                for hosted in {id(owners[sock]): owners[sock] for sock in ready}.values():
                    _serve(hosted, ready, next_us)
            if not ready or remaining_s <= 0.0 or stop:
                break


def _serve(hosted: HostedVehicle, ready: list, now_us: int) -> None:
    for index, link in enumerate(hosted.links):
        if link.socket in ready:
            for msg in link.poll(now_us):
                try:
                    hosted.vehicle.handle(index, msg, now_us)
                except Exception:
                    _report_bug(hosted, f"handling {msg.get_type()}")
    for event in hosted.signing.drain_events():
        hosted.vehicle.announce(event)
    hosted.vehicle.comm_errors = sum(link.stats().bad_datagrams for link in hosted.links)
    _send(hosted, now_us)


def _send(hosted: HostedVehicle, now_us: int) -> None:
    for target, msg in hosted.vehicle.drain_outbox():
        try:
            # A message for every link is recorded once in the .tlog, as sent on the first.
            for i, link in enumerate(hosted.links if target is None else (hosted.links[target],)):
                link.send(msg, now_us, record=i == 0)
        except (struct.error, ValueError, TypeError):
            _report_bug(hosted, f"packing {msg.get_type()}")


def _report_bug(hosted: HostedVehicle, what: str) -> None:
    """A bug triggered by one message costs that message, not the flight; the first is printed in full."""
    hosted.internal_errors += 1
    if hosted.internal_errors == 1:
        print(f"treehop-autopilot: internal error while {what} (reported once; the loop continues):", file=sys.stderr)
        traceback.print_exc()


def _log(hosted: HostedVehicle, now_us: int) -> None:
    vehicle, rerun = hosted.vehicle, hosted.rerun
    events = vehicle.drain_events()
    if hosted.report is not None:
        hosted.report.record(now_us, vehicle.sim.state.pos_ned_m)
    if rerun is None:
        return
    for event in events:
        rerun.event(event.time_us, int(event.severity), event.text)
    if rerun.wants_sample(now_us):
        rerun.mode(now_us, vehicle.commander.mode.name)
        rerun.signing(now_us, hosted.signing.counters)
        rerun.record(vehicle.log_sample())


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        ap = build(args)
    except UserError as exc:
        print(f"treehop-autopilot: error: {exc}", file=sys.stderr)
        return 2
    stop: list[bool] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.append(True))
    print("\n".join(ap.ready_lines), flush=True)
    wall_start_s = time.monotonic()
    try:
        run(ap, stop)
    finally:
        ap.close()
    wall_s = max(time.monotonic() - wall_start_s, 1e-9)
    for hosted in ap.hosted:
        print(_exit_line(ap, hosted, wall_s, len(ap.hosted) > 1), file=sys.stderr)
    return 0


def _exit_line(ap: Autopilot, hosted: HostedVehicle, wall_s: float, several: bool) -> str:
    bad = sum(link.stats().bad_datagrams for link in hosted.links)
    error = hosted.vehicle.estimation.position_error
    signing = hosted.signing
    return (f"treehop-autopilot: {f'instance {hosted.instance} ' if several else ''}stopped at "
            f"{ap.clock.now_us() / 1e6:.1f} s simulated after {ap.steps} steps "
            f"({ap.clock.now_us() * 1e-6 / wall_s:.1f}x achieved); {ap.driver.late_count} late re-anchors; "
            f"{bad} bad datagrams; {hosted.internal_errors} internal errors; "
            f"estimator position error RMS {error.rms_m:.3f} m, max {error.max_m:.3f} m; "
            f"signing {'on' if signing.active else 'off'}: {signing.counters.summary()}; "
            f"{hosted.vehicle.senders.summary()}")
