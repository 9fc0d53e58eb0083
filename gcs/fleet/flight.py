"""`treehop-gcs fly MAP --vehicles N --spawn-autopilot`: N vehicles planned, deconflicted and flown at once.

One spawned autopilot process hosts instances I..I+N-1 (treehop-autopilot --vehicles N, each given its start);
the ground station connects to each on its own API port, plans each vehicle with RRT* (seed + k) and gives
vehicle k the start delay that keeps it clear of vehicles 0..k-1 (gcs/fleet/deconflict.py). Each vehicle is
flown by the one-vehicle FlightProcedure in its own thread, in OFFBOARD (the delays are in time, and only a
timed stream keeps to them): its stream rests at its start for its delay, and all trajectories begin at one
instant of the shared simulated clock (StartTogether). The run folder holds summary-K.json per vehicle K
(the one-vehicle summary.json's fields, and `fleet`: vehicle, instance, start_delay_s, failure), vehicle-K/
with its plan files, instance-J/ with the autopilot's logs of instance J, and gcs.rrd (the map and every
planned trajectory) in the same Rerun recording as the instances' autopilot.rrd files
(`rerun RUN/gcs.rrd RUN/instance-*/autopilot.rrd`).
"""

import argparse
import contextlib
import dataclasses
import io
import json
import pathlib
import sys
import threading
import time
import uuid
from collections.abc import Callable
from typing import TextIO, cast

import numpy as np
import rerun as rr

from gcs.commands.fly import HEARTBEAT_TIMEOUT_S, map_origin
from gcs.commands.plan import plan_options_from_args
from gcs.fleet.deconflict import TimedTrajectory, delayed, start_delay_s
from gcs.flight.flight_link import FlightError, FlightLink
from gcs.flight.gcs_heartbeat import GcsHeartbeat
from gcs.flight.procedure import FlightInputs, FlightProcedure, wait_until_ready
from gcs.flight.recorder import FlightRecord
from gcs.flight.rerun_recording import open_recording
from gcs.flight.spawn import AutopilotLaunch, SpawnedAutopilot
from gcs.flight.status_line import StatusLine
from gcs.flight.summary import FlightFacts, FlightSummary, summarize
from gcs.flight.truth import load_truth
from gcs.link.connection import GcsConnection
from gcs.planning import FlightPlan, plan_flight
from gcs.rerun_plan import log_map
from gcs.run_folder import write_plan_files
from sim import vec3
from sim.environment import parse_wind
from sim.errors import UserError
from sim.mavlink import INSTANCE_MAX, px4_ports
from sim.mavlink.signing_key import read_key_file
from sim.world import World, load_map, parse_point
from sim.world.fleet import fleet_points

GO_AFTER_US = 500_000
"""The common start is this long after the last vehicle is ready: every thread sees it before it comes."""
TOGETHER_TIMEOUT_S = 60.0
_UNSUPPORTED = (("connect", "--connect"), ("sysid", "--sysid"), ("link_drop", "--link-drop"),
                ("link_jitter", "--link-jitter"), ("link_outage", "--link-outage"))
_PLAN_RGB = ((255, 255, 255), (255, 200, 0), (0, 220, 255), (255, 90, 200))


class StartTogether:
    """All vehicles' trajectories begin at one instant of the shared clock: each arrives (streaming its first
    setpoint) and waits; the last to arrive sets the instant GO_AFTER_US ahead. A vehicle that fails releases
    the others with a FlightError instead of leaving them waiting."""

    def __init__(self, count: int) -> None:
        self._count = count
        self._arrived = 0
        self._lock = threading.Lock()
        self.go_us: int | None = None
        self.abandoned = False

    def waiter(self, link: FlightLink) -> Callable[[], None]:
        def wait() -> None:
            with self._lock:
                self._arrived += 1
                if self._arrived == self._count:
                    self.go_us = link.view.time_us + GO_AFTER_US
            link.wait_until(self._released(link), TOGETHER_TIMEOUT_S, "the other vehicles to be ready")
        return wait

    def _released(self, link: FlightLink) -> Callable[[], bool]:
        def released() -> bool:
            if self.abandoned:
                raise FlightError("another vehicle's flight failed before the common start")
            return self.go_us is not None and link.view.time_us >= self.go_us
        return released


class VehicleLines(io.TextIOBase):
    """One vehicle's status lines and events on the shared stderr, each line led by "vehicle K: ". Not a
    terminal, so StatusLine prints plain lines: several vehicles cannot share one redrawn line."""

    _lock = threading.Lock()

    def __init__(self, index: int, stream: TextIO = sys.stderr) -> None:
        super().__init__()
        self._prefix = f"vehicle {index}: "
        self._stream = stream

    def write(self, text: str) -> int:
        with self._lock:
            self._stream.write("".join(self._prefix + line for line in text.splitlines(keepends=True)))
            self._stream.flush()
        return len(text)


@dataclasses.dataclass
class Member:
    """One vehicle of the fleet: its instance, link, record, plan and how its flight ended."""

    index: int
    instance: int
    link: FlightLink
    record: FlightRecord
    start_enu_m: np.ndarray
    goal_enu_m: np.ndarray
    plan: FlightPlan | None = None
    delay_s: float = 0.0
    failure: str | None = None


def run_fleet(args: argparse.Namespace) -> int:
    wall_start_s = time.monotonic()
    count = _check_args(args)
    world_map = load_map(args.map)
    options = plan_options_from_args(args)
    world = World(world_map, margin_m=options.margin_m)
    separation_m = 2.0 * float(np.linalg.norm(options.vehicle_half_extents_m)) + options.margin_m
    starts, goals = (fleet_points(world, [parse_point(t, role) for t in texts], count, role, separation_m)
                     for role, texts in (("start", args.start), ("goal", args.goal)))
    run_dir = args.run_dir or pathlib.Path("runs") / f"{args.map.stem}-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir.mkdir(parents=True, exist_ok=True)
    recording_id = str(uuid.uuid4())
    wind = None if args.wind is None else parse_wind(args.wind)
    signing_key = read_key_file(args.signing_key) if args.signing_key is not None else None
    with contextlib.ExitStack() as cleanup:
        autopilot = SpawnedAutopilot(AutopilotLaunch(
            args.map, vec3.as_vec3(starts[0]), args.instance, args.speedup, run_dir, recording_id, wind,
            args.signing_key, tuple(args.fail), tuple(vec3.as_vec3(s) for s in starts[1:])))
        cleanup.callback(autopilot.stop)
        print(f"waiting for the spawned autopilot's {count} vehicles to open their ports", flush=True)
        autopilot.wait_ready()
        members = []
        for k, (start, goal) in enumerate(zip(starts, goals, strict=True)):
            instance = args.instance + k
            connection = GcsConnection(f"udpin:127.0.0.1:{px4_ports(instance).api_remote}", None,
                                       peer_system=instance + 1, signing_key=signing_key)
            cleanup.callback(connection.close)
            record = FlightRecord()
            link = FlightLink(connection, instance + 1, observers=(record.observe,))
            link.tickers += [GcsHeartbeat(link.send, link.estimated_now_us).tick, autopilot.check_running]
            members.append(Member(k, instance, link, record, start, goal))
        for member in members:
            _connect(member, autopilot)
        _plan(members, world_map, dataclasses.replace(options, home=map_origin(members[0].link)), separation_m)
        _log_plans(run_dir, recording_id, world_map, world, members, cleanup)
        _fly(members)
        autopilot.stop()  # the instances write their truth.csv and estimator.json as it exits
        summaries = [_summary(m, args, world, run_dir, wall_start_s) for m in members]
    for member, summary in zip(members, summaries, strict=True):
        print(f"vehicle {member.index} (instance {member.instance}, start delay {member.delay_s:.1f} s):")
        print(summary.table())
    print(f"run folder: {run_dir}\nopen the recording: rerun {run_dir}/gcs.rrd {run_dir}/instance-*/autopilot.rrd")
    failed = [m for m in members if m.failure is not None]
    for member in failed:
        print(f"{args.prog}: error: vehicle {member.index}'s flight failed: {member.failure}", flush=True)
    return 1 if failed or not all(s.reached_goal for s in summaries) else 0


def _check_args(args: argparse.Namespace) -> int:
    count = args.vehicles
    if not 2 <= count <= 20:
        raise UserError(f"--vehicles {count}: fly 2 to 20 vehicles at once (1 is a plain fly)")
    if not args.spawn_autopilot:
        raise UserError("--vehicles N flies a spawned autopilot hosting N instances: add --spawn-autopilot")
    for attribute, flag in _UNSUPPORTED:
        if getattr(args, attribute) is not None:
            raise UserError(f"{flag} is for one vehicle; with --vehicles each flies its own instance's API link")
    if args.mode == "mission":
        raise UserError("several vehicles fly OFFBOARD: their start delays are in time, which only a timed "
                        "stream keeps; drop --mode mission")
    if not 0 <= args.instance <= INSTANCE_MAX - count + 1:
        raise UserError(f"--instance {args.instance}: instances {args.instance}..{args.instance + count - 1} "
                        f"must be within 0..{INSTANCE_MAX}")
    if args.viewer:
        raise UserError("--viewer shows one vehicle's flight; open the run's recording after a --vehicles flight")
    return count


def _connect(member: Member, autopilot: SpawnedAutopilot) -> None:
    link = member.link
    if not link.wait_for_heartbeat(HEARTBEAT_TIMEOUT_S, autopilot.check_alive):
        raise UserError(f"no heartbeat from instance {member.instance} within {HEARTBEAT_TIMEOUT_S:.0f} s")
    try:
        wait_until_ready(link, member.start_enu_m)
    except FlightError as error:
        raise UserError(f"instance {member.instance} is not ready to fly: {error}") from None


def _plan(members: list[Member], world_map, options, separation_m: float) -> None:
    """Each vehicle planned alone, then delayed until it keeps clear of the ones planned before it."""
    timed: list[TimedTrajectory] = []
    for member in members:
        plan = plan_flight(world_map, member.start_enu_m, member.goal_enu_m,
                           dataclasses.replace(options, seed=options.seed + member.index))
        member.plan, member.delay_s = plan, start_delay_s(plan.trajectory, timed, separation_m, vehicle=member.index)
        timed.append(TimedTrajectory(plan.trajectory, member.delay_s))
        print(f"vehicle {member.index}: planned {plan.stats.trajectory_length_m:.2f} m, "
              f"{plan.stats.duration_s:.1f} s, start delay {member.delay_s:.1f} s", flush=True)


def _log_plans(run_dir: pathlib.Path, recording_id: str, world_map, world: World, members: list[Member],
               cleanup: contextlib.ExitStack) -> None:
    rec = open_recording(run_dir / "gcs.rrd", recording_id)
    cleanup.callback(rec.disconnect)
    log_map(rec, world_map, world)
    for member in members:
        plan = member.plan
        assert plan is not None
        write_plan_files(plan, run_dir / f"vehicle-{member.index}")
        colour = _PLAN_RGB[member.index % len(_PLAN_RGB)]
        rec.log(f"world/plan-{member.index}/trajectory",
                rr.LineStrips3D([plan.trajectory.pos_enu_m], radii=0.03, colors=[colour]), static=True)
        rec.log(f"world/plan-{member.index}/start", rr.Points3D([plan.start_enu_m], radii=0.15, colors=[colour]),
                static=True)
        rec.log(f"world/plan-{member.index}/goal", rr.Points3D([plan.goal_enu_m], radii=0.15, colors=[colour]),
                static=True)


def _fly(members: list[Member]) -> None:
    together = StartTogether(len(members))

    def fly(member: Member) -> None:
        plan = member.plan
        assert plan is not None
        inputs = FlightInputs(plan.mission_items, delayed(plan.trajectory, member.delay_s), plan.home_enu_m,
                              plan.goal_enu_m, "offboard")
        status = StatusLine(cast(TextIO, VehicleLines(member.index)))
        member.link.on_note = status.event
        procedure = FlightProcedure(member.link, inputs, member.record, status)
        procedure.before_follow = together.waiter(member.link)
        try:
            procedure.run()
        except (FlightError, UserError) as error:
            member.failure = str(error)
            together.abandoned = True

    threads = [threading.Thread(target=fly, args=(m,), name=f"vehicle-{m.index}") for m in members]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()


def _summary(member: Member, args: argparse.Namespace, world: World, run_dir: pathlib.Path,
             wall_start_s: float) -> FlightSummary:
    plan, link = member.plan, member.link
    assert plan is not None
    facts = FlightFacts(str(args.map), member.start_enu_m, member.goal_enu_m, args.seed + member.index, "offboard",
                        args.speedup, delayed(plan.trajectory, member.delay_s).pos_enu_m,
                        len(link.view.crash_reports), time.monotonic() - wall_start_s, False, link.wall_s(),
                        tuple(link.view.events))
    summary = summarize(member.record, facts, world, load_truth(run_dir / f"instance-{member.instance}"))
    path = run_dir / f"summary-{member.index}.json"
    summary.write(path)
    fields = json.loads(path.read_text())
    fields["fleet"] = {"vehicle": member.index, "instance": member.instance, "start_delay_s": member.delay_s,
                       "failure": member.failure}
    path.write_text(json.dumps(fields, indent=2) + "\n")
    return summary
