"""One instance that treehop-autopilot hosts: its vehicle, its links, logs and state folder.

`host_vehicle(...)` builds it as PX4 SITL's instance I would be: system id I+1, its px4_ports(I),
its own state folder; `autopilot/main.py` hosts one per --vehicles and steps them on one clock.
"""

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from autopilot.assembly import Spawn, assemble_vehicle
from autopilot.failure.schedule import parse_failure
from autopilot.instance_state import InstanceState, restore_fence, restore_mission, restore_params, restore_rally
from autopilot.link import UdpLink
from autopilot.params import ParamStore, load_params_file
from autopilot.run_report import RunReport
from autopilot.signing_gate import SigningGate
from autopilot.state_dir import SigningState, StateDir
from autopilot.telemetry.streams import GCS_RATES_HZ, ONBOARD_RATES_HZ
from autopilot.tlog import TlogWriter
from autopilot.vehicle import Vehicle
from sim.clock import SPEEDUP_MAX
from sim.environment import parse_wind
from sim.errors import UserError
from sim.geodesy import LocalProjection
from sim.mavlink import px4_ports
from sim.mavlink.signing import SigningClock
from sim.mavlink.signing_key import read_key_file

if TYPE_CHECKING:
    from autopilot.mission.fence import RallyStore
    from autopilot.mission.store import MissionStore
    from autopilot.rerun_log import AutopilotRerunLog

LOCALHOST = "127.0.0.1"
TLOG_NAME, RRD_NAME = "flight.tlog", "autopilot.rrd"
GCS_LINK, API_LINK = 0, 1
# MAVSDK resends an unanswered command for about 2 s of wall time; recognised duplicates within
# this much wall time (scaled to simulated time by the speed-up) are answered, not run again.
RETRANSMIT_WINDOW_WALL_S = 3.0
MAX_SPEEDUP_WINDOW_FACTOR = 100.0  # at --speedup max, the window as if the machine reached 100x


@dataclass(frozen=True, slots=True)
class Placement:
    """Where one hosted instance lives: its number, spawn, the shared map projection, its folders."""

    instance: int
    spawn: Spawn
    origin: LocalProjection
    run_dir: Path | None
    state_dir: StateDir | None
    seed: int


@dataclass
class HostedVehicle:
    """One instance's vehicle with its links, logs and state keeper."""

    instance: int
    vehicle: Vehicle
    links: list[UdpLink]
    signing: SigningGate
    state: InstanceState | None
    tlog: TlogWriter | None
    rerun: "AutopilotRerunLog | None"
    report: RunReport | None
    run_dir: Path | None = None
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


def host_vehicle(args: argparse.Namespace, place: Placement) -> HostedVehicle:
    """The instance's vehicle, links and logs; UserError for a bad parameter file, port or folder.

    Opened links are closed again when a later step fails, so a failed start leaves no port bound."""
    spawn, state_dir = place.spawn, place.state_dir
    store = ParamStore.default(spawn.vehicle_params)
    if state_dir is not None and not args.reset_params:
        restore_params(state_dir, store)
    if args.params is not None:
        load_params_file(store, args.params)
    failures_at = tuple(parse_failure(text) for text in args.fail)
    if args.wind is not None:
        wind = parse_wind(args.wind)
        store.set_many({"SIM_WIND_SPD": wind.speed_mps, "SIM_WIND_DIR": wind.from_deg,
                        "SIM_WIND_TURB": wind.turbulence_mps})
    system_id = place.instance + 1
    store.set("MAV_SYS_ID", system_id)
    rates = [GCS_RATES_HZ, ONBOARD_RATES_HZ] + [GCS_RATES_HZ] * len(args.out)
    window_factor = MAX_SPEEDUP_WINDOW_FACTOR if args.speedup == SPEEDUP_MAX else args.speedup
    vehicle, mission = assemble_vehicle(spawn, store, place.origin, system_id, rates, math.radians(args.yaw),
                                        int(RETRANSMIT_WINDOW_WALL_S * window_factor * 1e6), place.seed, failures_at)
    vehicle.epoch_unix_us = int(time.time() * 1e6) - vehicle.sim.time_us
    if state_dir is not None and not args.reset_params:
        restore_mission(state_dir, mission.store)
        restore_fence(state_dir, vehicle.fence_store)
        restore_rally(state_dir, mission.server.rally)
    signing, state = _signing(args, state_dir, vehicle, mission.store, mission.server.rally)
    tlog = report = None
    if place.run_dir is not None:
        try:
            place.run_dir.mkdir(parents=True, exist_ok=True)
            tlog = TlogWriter(place.run_dir / TLOG_NAME, epoch_unix_us=int(time.time() * 1e6))
            report = RunReport(place.run_dir, place.seed)
        except OSError as exc:
            raise UserError(f"--run-dir {place.run_dir}: {exc.strerror}: choose a folder you can write") from None
    hosted = HostedVehicle(place.instance, vehicle, open_links(args, place.instance, system_id, tlog), signing,
                           state, tlog, None, report, place.run_dir)
    for index, link in enumerate(hosted.links):
        link.attach_signing(signing, index, secure=index == API_LINK)
    return hosted


def open_rerun(hosted: HostedVehicle, args: argparse.Namespace, place: Placement, recording_id: str,
               entity_suffix: str) -> None:
    """The instance's autopilot.rrd in its run folder, its entities named with `entity_suffix` ("" for one)."""
    from autopilot.rerun_log import AutopilotRerunLog, flush_interval_for  # rerun takes ~0.4 s to import

    assert place.run_dir is not None
    hosted.rerun = AutopilotRerunLog(place.run_dir / RRD_NAME, recording_id,
                                     place.spawn.vehicle_params.box_half_extents_m,
                                     flush_interval_for(args.speedup), entity_suffix)


def default_state_dir(args: argparse.Namespace, instance: int, hosts_several: bool) -> StateDir | None:
    """--state-dir (a folder per instance inside it when hosting several), else one per instance beside
    the run folder, as PX4 SITL's per-instance rootfs; none without either."""
    if args.state_dir is not None:
        return StateDir(args.state_dir / f"instance-{instance}" if hosts_several else args.state_dir)
    if args.run_dir is not None:
        return StateDir(args.run_dir.resolve().parent / "state" / f"instance-{instance}")
    return None


def _signing(args: argparse.Namespace, state_dir: StateDir | None, vehicle: Vehicle, mission: "MissionStore",
             rally: "RallyStore") -> tuple[SigningGate, InstanceState | None]:
    """The signing policy with its key (--signing-key, else one provisioned earlier) and the state keeper."""
    stored = state_dir.load_signing() if state_dir is not None else SigningState(None, 0)
    key = read_key_file(args.signing_key) if args.signing_key is not None else stored.key
    clock = SigningClock(time.time, stored.timestamp)
    state = None
    if state_dir is not None:
        state = InstanceState(state_dir, vehicle.store, mission, clock, stored.key, time.monotonic, args.reset_params,
                              vehicle.fence_store, rally)
        for problem in state_dir.problems:
            print(f"treehop-autopilot: state folder {state_dir.path}: {problem}", file=sys.stderr)
    gate = SigningGate(vehicle.store, clock, key, vehicle.system_id, armed=lambda: vehicle.commander.armed,
                       on_key_change=state.key_changed if state is not None else lambda key: None)
    vehicle.senders.signing_active = lambda: gate.active
    return gate, state


def open_links(args: argparse.Namespace, instance: int, system_id: int, tlog: TlogWriter | None) -> list[UdpLink]:
    ports = px4_ports(instance)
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
