"""treehop-autopilot: a simulated PX4-style quadrotor served over MAVLink 2 / UDP, like PX4 SITL.

    treehop-autopilot [--map MAP] [--start X,Y,Z] [--yaw DEG] [--instance I] [--speedup N]
                      [--vehicle NAME] [--params FILE] [--home LAT,LON,ALT | --origin LAT,LON,ALT]
                      [--out udp:HOST:PORT ...] [--run-dir DIR] [--rerun-recording-id ID]
                      [--wind SPEED,DIR[,TURB]] [--seed N] [--signing-key FILE] [--state-dir DIR]
                      [--reset-params] [--fail UNIT:TYPE[:N]@S ...]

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
SIGINT or SIGTERM stops it cleanly; a user error prints one line and exits with status 2.
"""

import os

os.environ["MAVLINK20"] = "1"  # before pymavlink is imported anywhere

import argparse
import math
import select
import signal
import struct
import sys
import time
import traceback
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from autopilot.assembly import assemble_vehicle, spawn_point
from autopilot.failure.schedule import FAIL_SYNTAX, parse_failure
from autopilot.instance_state import InstanceState, restore_fence, restore_mission, restore_params
from autopilot.link import UdpLink
from autopilot.params import ParamStore, load_params_file
from autopilot.run_report import RunReport
from autopilot.signing_gate import SigningGate
from autopilot.state_dir import SigningState, StateDir
from autopilot.telemetry.streams import GCS_RATES_HZ, ONBOARD_RATES_HZ
from autopilot.tlog import TlogWriter
from autopilot.vehicle import Vehicle
from sim.clock import (
    SPEEDUP_MAX,
    FreeRunningDriver,
    RealTimeDriver,
    SimClock,
    format_speedup,
    make_driver,
    parse_speedup,
)
from sim.environment import parse_wind
from sim.errors import AUTOPILOT_READY_PREFIX, UserError
from sim.geodesy import DEFAULT_HOME, LocalProjection, projection_placing
from sim.mavlink import INSTANCE_MAX, px4_ports
from sim.mavlink.signing import SigningClock
from sim.mavlink.signing_key import read_key_file
from sim.quadrotor import DEFAULT_PRESET, PHYSICS_DT_US, load_vehicle
from sim.world import load_map, px4_field, resolve_endpoint

if TYPE_CHECKING:
    from autopilot.mission.store import MissionStore
    from autopilot.rerun_log import AutopilotRerunLog

LOCALHOST = "127.0.0.1"
TLOG_NAME, RRD_NAME = "flight.tlog", "autopilot.rrd"
GCS_LINK, API_LINK = 0, 1
# MAVSDK resends an unanswered command for about 2 s of wall time; recognised duplicates within
# this much wall time (scaled to simulated time by the speed-up) are answered, not run again.
RETRANSMIT_WINDOW_WALL_S = 3.0
MAX_SPEEDUP_WINDOW_FACTOR = 100.0  # at --speedup max, the window as if the machine reached 100x
# Bounded receive work: at most this many reads (of up to 64 datagrams) per link per physics step,
# so a flood delays the physics by a bounded amount; the kernel's buffer holds the rest until the next step.
_READS_PER_LINK_PER_STEP = 2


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
    p.add_argument("--start", type=lambda t: _numbers(t, 3, "--start"),
                   help="X,Y,Z ENU metres: the vehicle spawns landed below it (default: the map's '# start')")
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
    args = p.parse_args(argv)
    if not 0 <= args.instance <= INSTANCE_MAX:
        p.error(f"--instance {args.instance}: must be in [0, {INSTANCE_MAX}]")
    return args


@dataclass
class Autopilot:
    """The running process: the vehicle, its links and logs, the clock."""

    vehicle: Vehicle
    links: list[UdpLink]
    clock: SimClock
    driver: RealTimeDriver | FreeRunningDriver
    ready_line: str
    tlog: TlogWriter | None
    rerun: "AutopilotRerunLog | None"
    signing: SigningGate
    state: InstanceState | None
    report: RunReport | None = None
    steps: int = 0
    internal_errors: int = 0

    def close(self) -> None:
        if self.report is not None:
            self.report.write(self.vehicle.estimation)
        if self.state is not None:
            self.state.save_signing()
        if self.rerun is not None:
            self.rerun.close()
        if self.tlog is not None:
            self.tlog.close()
        for link in self.links:
            link.close()


def build(args: argparse.Namespace) -> Autopilot:
    """Everything the loop needs; UserError for a bad map, start, vehicle, parameter file or port."""
    vehicle_params = load_vehicle(args.vehicle)
    world_map = px4_field() if args.map is None else load_map(args.map)
    spawn = spawn_point(world_map, vehicle_params, resolve_endpoint(world_map, args.start, "start"))
    x, y, _ = spawn.start_enu_m
    hz = vehicle_params.box_half_extents_m[2]
    state_dir = _state_dir(args)
    store = ParamStore.default(vehicle_params)
    if state_dir is not None and not args.reset_params:
        restore_params(state_dir, store)
    if args.params is not None:
        load_params_file(store, args.params)
    if args.seed < 0:
        raise UserError(f"--seed {args.seed}: must be a whole number >= 0")
    failures_at = tuple(parse_failure(text) for text in args.fail)
    if args.wind is not None:
        wind = parse_wind(args.wind)
        store.set_many({"SIM_WIND_SPD": wind.speed_mps, "SIM_WIND_DIR": wind.from_deg,
                        "SIM_WIND_TURB": wind.turbulence_mps})
    system_id = args.instance + 1
    store.set("MAV_SYS_ID", system_id)
    rates = [GCS_RATES_HZ, ONBOARD_RATES_HZ] + [GCS_RATES_HZ] * len(args.out)
    vehicle, mission = assemble_vehicle(
        spawn, store, _placed(args, spawn.ground_ned_m), system_id, rates, math.radians(args.yaw),
        int(RETRANSMIT_WINDOW_WALL_S * _window_factor(args.speedup) * 1e6), args.seed, failures_at)
    vehicle.epoch_unix_us = int(time.time() * 1e6) - vehicle.sim.time_us
    if state_dir is not None and not args.reset_params:
        restore_mission(state_dir, mission.store)
        restore_fence(state_dir, vehicle.fence_store)
    signing, state = _signing(args, state_dir, vehicle, mission.store)
    tlog = rerun = report = None
    if args.run_dir is not None:
        try:
            args.run_dir.mkdir(parents=True, exist_ok=True)
            tlog = TlogWriter(args.run_dir / TLOG_NAME, epoch_unix_us=int(time.time() * 1e6))
            report = RunReport(args.run_dir, args.seed)
        except OSError as exc:
            raise UserError(f"--run-dir {args.run_dir}: {exc.strerror}: choose a folder you can write") from None
    links = open_links(args, system_id, tlog)
    for index, link in enumerate(links):
        link.attach_signing(signing, index, secure=index == API_LINK)
    if args.run_dir is not None:
        from autopilot.rerun_log import AutopilotRerunLog, flush_interval_for  # rerun takes ~0.4 s to import

        recording_id = args.rerun_recording_id or str(uuid.uuid4())
        rerun = AutopilotRerunLog(args.run_dir / RRD_NAME, recording_id, vehicle_params.box_half_extents_m,
                                  flush_interval_for(args.speedup))
    ports = ", ".join(f"{link.name} link UDP {link.bind_port} -> {link.peers[0][1]}" for link in links)
    ready = (f"{AUTOPILOT_READY_PREFIX} instance {args.instance}, system id {system_id}, {ports}, map "
             f"{world_map.name}, spawned at ({x:.2f}, {y:.2f}, {-spawn.spawn_ned_m[2] - hz:.2f}) m ENU, speed-up "
             f"{format_speedup(args.speedup)}, run folder {args.run_dir if args.run_dir is not None else '(none)'}")
    return Autopilot(vehicle, links, SimClock(), make_driver(args.speedup), ready, tlog, rerun, signing, state, report)


def _window_factor(speedup: float) -> float:
    return MAX_SPEEDUP_WINDOW_FACTOR if speedup == SPEEDUP_MAX else speedup


def _state_dir(args: argparse.Namespace) -> StateDir | None:
    """--state-dir, else a folder per instance beside the run folder (as PX4 SITL's per-instance rootfs)."""
    path = args.state_dir
    if path is None and args.run_dir is not None:
        path = args.run_dir.resolve().parent / "state" / f"instance-{args.instance}"
    return None if path is None else StateDir(path)


def _signing(args: argparse.Namespace, state_dir: StateDir | None, vehicle: Vehicle,
             mission: "MissionStore") -> tuple[SigningGate, InstanceState | None]:
    """The signing policy with its key (--signing-key, else one provisioned earlier) and the state keeper."""
    stored = state_dir.load_signing() if state_dir is not None else SigningState(None, 0)
    key = read_key_file(args.signing_key) if args.signing_key is not None else stored.key
    clock = SigningClock(time.time, stored.timestamp)
    state = None
    if state_dir is not None:
        state = InstanceState(state_dir, vehicle.store, mission, clock, stored.key, time.monotonic, args.reset_params,
                              vehicle.fence_store)
        for problem in state_dir.problems:
            print(f"treehop-autopilot: state folder {state_dir.path}: {problem}", file=sys.stderr)
    gate = SigningGate(vehicle.store, clock, key, vehicle.system_id, armed=lambda: vehicle.commander.armed,
                       on_key_change=state.key_changed if state is not None else lambda key: None)
    vehicle.senders.signing_active = lambda: gate.active
    return gate, state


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


def open_links(args: argparse.Namespace, system_id: int, tlog: TlogWriter | None) -> list[UdpLink]:
    i = args.instance
    ports = px4_ports(i)
    specs = [("GCS", ports.gcs_bind, (LOCALHOST, ports.gcs_remote)),
             ("API", ports.api_bind, (LOCALHOST, ports.api_remote))]
    specs += [(f"out {host}:{port}", 0, (host, port)) for host, port in args.out]
    links: list[UdpLink] = []
    try:
        for name, bind_port, remote in specs:
            links.append(UdpLink(name, bind_port, remote, system_id, 1, tlog, link_id=len(links)))
    except UserError:
        for link in links:
            link.close()
        raise
    return links


def run(ap: Autopilot, stop: list[bool]) -> None:
    """The main loop: one physics step, then wait for its wall time while serving the sockets."""
    sockets = [link.socket for link in ap.links]
    while not stop:
        now_us = ap.clock.now_us()
        ap.vehicle.step(now_us)
        ap.steps += 1
        if ap.state is not None:
            ap.state.update()
        _log(ap, now_us)
        _send(ap, now_us)
        next_us = ap.clock.advance_us(PHYSICS_DT_US)
        waiting, reads_left = sockets, None  # the counts are made only on a step that reads something
        while True:
            remaining_s = ap.driver.seconds_until(next_us)
            ready = select.select(waiting, [], [], max(0.0, remaining_s))[0]
            if ready:
                _serve(ap, ready, next_us)
                reads_left = reads_left or dict.fromkeys(sockets, _READS_PER_LINK_PER_STEP)
                for sock in ready:
                    reads_left[sock] -= 1
                waiting = [sock for sock, left in reads_left.items() if left]
            if not ready or remaining_s <= 0.0 or stop:
                break


def _serve(ap: Autopilot, ready: list, now_us: int) -> None:
    for index, link in enumerate(ap.links):
        if link.socket in ready:
            for msg in link.poll(now_us):
                try:
                    ap.vehicle.handle(index, msg, now_us)
                except Exception:
                    _report_bug(ap, f"handling {msg.get_type()}")
    for event in ap.signing.drain_events():
        ap.vehicle.announce(event)
    ap.vehicle.comm_errors = sum(link.stats().bad_datagrams for link in ap.links)
    _send(ap, now_us)


def _send(ap: Autopilot, now_us: int) -> None:
    for target, msg in ap.vehicle.drain_outbox():
        try:
            # A message for every link is recorded once in the .tlog, as sent on the first.
            for i, link in enumerate(ap.links if target is None else (ap.links[target],)):
                link.send(msg, now_us, record=i == 0)
        except (struct.error, ValueError, TypeError):
            _report_bug(ap, f"packing {msg.get_type()}")


def _report_bug(ap: Autopilot, what: str) -> None:
    """A bug triggered by one message costs that message, not the flight; the first is printed in full."""
    ap.internal_errors += 1
    if ap.internal_errors == 1:
        print(f"treehop-autopilot: internal error while {what} (reported once; the loop continues):", file=sys.stderr)
        traceback.print_exc()


def _log(ap: Autopilot, now_us: int) -> None:
    events = ap.vehicle.drain_events()
    if ap.report is not None:
        ap.report.record(now_us, ap.vehicle.sim.state.pos_ned_m)
    if ap.rerun is None:
        return
    for event in events:
        ap.rerun.event(event.time_us, int(event.severity), event.text)
    if ap.rerun.wants_sample(now_us):
        ap.rerun.mode(now_us, ap.vehicle.commander.mode.name)
        ap.rerun.signing(now_us, ap.signing.counters)
        ap.rerun.record(ap.vehicle.log_sample())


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
    print(ap.ready_line, flush=True)
    wall_start_s = time.monotonic()
    try:
        run(ap, stop)
    finally:
        ap.close()
    bad = sum(link.stats().bad_datagrams for link in ap.links)
    error = ap.vehicle.estimation.position_error
    wall_s = max(time.monotonic() - wall_start_s, 1e-9)
    print(f"treehop-autopilot: stopped at {ap.clock.now_us() / 1e6:.1f} s simulated after {ap.steps} steps "
          f"({ap.clock.now_us() * 1e-6 / wall_s:.1f}x achieved); {ap.driver.late_count} late re-anchors; "
          f"{bad} bad datagrams; {ap.internal_errors} internal errors; "
          f"estimator position error RMS {error.rms_m:.3f} m, max {error.max_m:.3f} m; "
          f"signing {'on' if ap.signing.active else 'off'}: {ap.signing.counters.summary()}; "
          f"{ap.vehicle.senders.summary()}", file=sys.stderr)
    return 0
