"""Benchmark the mission link: transfer times on loopback, and mission versus offboard tracking.

    .venv/bin/python tools/bench_mission_link.py [--instance 39] [--map maps/forest.txt] [--seed 1]
                                                 [--transfer-map maps/open.txt]

(1) Upload and download time of 100 and 1000 items to the real `treehop-autopilot` at speed-up 1,
    over loopback UDP, with the GCS's own MissionUploader / MissionDownloader on a pymavlink
    connection (wall clock, from the first MISSION_COUNT / MISSION_REQUEST_LIST to the last ACK).
(2) Tracking error when the same planner trajectory (RRT* -> B-spline -> timing, for the map) is
    flown as a mission through the MissionExecutive and as an offboard stream of
    SET_POSITION_TARGET_LOCAL_NED (position + velocity + acceleration, 50 Hz) through
    OffboardInput: the real quadrotor model and FlightControl, free-running, no sockets. The error
    is the distance from the vehicle to the trajectory's position at the same time (RMS, max).
Targets: 1000 items <= 2 s each way; mission RMS and max within 1.5x of offboard.
Prints a table, then one JSON line.
"""

import os

os.environ["MAVLINK20"] = "1"

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from autopilot.flight_control import FlightControl  # noqa: E402
from autopilot.land_detector import LandDetector  # noqa: E402
from autopilot.mission.geometry import MissionFrames  # noqa: E402
from autopilot.mission.store import MissionStore  # noqa: E402
from autopilot.navigator.mission import MissionExecutive  # noqa: E402
from autopilot.offboard import OffboardInput  # noqa: E402
from autopilot.params import ParamStore  # noqa: E402
from gcs.link.mission_transfer import MissionDownloader, MissionUploader, Target  # noqa: E402
from gcs.planning import PlanOptions, plan_flight  # noqa: E402
from sim.frames import enu_to_ned  # noqa: E402
from sim.geodesy import DEFAULT_HOME, LocalProjection  # noqa: E402
from sim.mavlink import MissionItem  # noqa: E402  # noqa: E402
from sim.quadrotor import PHYSICS_DT_US, QuadrotorSim, load_vehicle  # noqa: E402
from sim.world import load_map  # noqa: E402
from tests.autopilot_process import mavlink_client, running_autopilot  # noqa: E402

COUNTS = (100, 1000)
TRANSFER_TARGET_S = 2.0
TRACKING_RATIO_TARGET = 1.5
COMMANDER_PERIOD_US = 20_000
STREAM_PERIOD_US = 20_000


def transfer_items(n: int) -> list[MissionItem]:
    """n waypoints inside the map; altitudes are float32 values so that they come back exactly."""
    lat0, lon0 = round(DEFAULT_HOME[0] * 1e7), round(DEFAULT_HOME[1] * 1e7)
    return [MissionItem(seq, 6, 16, int(seq == 0), 1, 0.0, 0.5, 0.0, math.nan,
                        lat0 + 900 + seq % 500 * 3, lon0 + 900 + seq % 500 * 5, 1.0 + seq / 1024.0) for seq in range(n)]


def run_transfer(mav, transfer, timeout_s: float = 60.0) -> float:
    """Drive a MissionUploader/Downloader over the connection; wall seconds until it is done."""
    began = time.monotonic()
    while not transfer.done and time.monotonic() - began < timeout_s:
        now_us = int(time.monotonic() * 1e6)
        for msg in transfer.tick(now_us):
            mav.mav.send(msg)
        msg = mav.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_COUNT",
                                   "MISSION_ITEM_INT"], blocking=True, timeout=0.01)
        if msg is not None:
            for reply in transfer.on_message(msg, int(time.monotonic() * 1e6)):
                mav.mav.send(reply)
    if not transfer.succeeded:
        raise SystemExit(f"transfer failed: {transfer.error}")
    return time.monotonic() - began


def transfer_times(instance: int, map_path: Path) -> dict[int, tuple[float, float]]:
    times = {}
    world_map = load_map(map_path)
    with running_autopilot(instance, map_path, tuple(world_map.start_enu_m), speedup=1.0) as ap:  # items fit open.txt
        mav = mavlink_client(ap)
        mav.wait_heartbeat(timeout=10)
        target = Target(ap.system_id, 1, 245, 190)
        for n in COUNTS:
            items = transfer_items(n)
            up_s = run_transfer(mav, MissionUploader(items, target))
            downloader = MissionDownloader(target)
            down_s = run_transfer(mav, downloader)
            if [repr(i) for i in downloader.items] != [repr(i) for i in items]:
                raise SystemExit(f"the {n}-item download differs from the upload")
            times[n] = (up_s, down_s)
        mav.close()
    return times


class ClosedLoop:
    """The quadrotor model and FlightControl at 500 Hz, a setpoint source asked at 50 Hz."""

    def __init__(self, world_map, home_ned_m) -> None:
        vehicle = load_vehicle("tello")
        self.params = ParamStore.default(vehicle)
        self.sim = QuadrotorSim(vehicle, world_map, home_ned_m)
        self.fc = FlightControl(self.params, vehicle)
        self.land_detector = LandDetector(self.params, vehicle)
        self.setpoint = None

    def fly(self, setpoint_at, until_s: float, done=lambda: False) -> list[tuple[int, tuple]]:
        track = []
        end_us = self.sim.time_us + int(until_s * 1e6)
        while self.sim.time_us < end_us and self.sim.crash is None and not done():
            now_us, state = self.sim.time_us, self.sim.state
            if now_us % COMMANDER_PERIOD_US == 0:
                self.setpoint = setpoint_at(state, now_us, self._landed(state, now_us))
                track.append((now_us, state.pos_ned_m))
            self.sim.step(self.fc.update(state, self.setpoint, now_us), PHYSICS_DT_US * 1e-6)
        if self.sim.crash is not None:
            raise SystemExit(f"crash: {self.sim.crash.what}")
        return track

    def _landed(self, state, now_us: int) -> bool:
        flying = self.setpoint is not None
        thrust = self.fc.snapshot.thrust_norm if flying else 0.0
        return self.land_detector.update(state, thrust, self.setpoint.vel_ned_mps[2] if flying else 0.0, now_us).landed


def tracking_errors(track, t0_us: int, t_s: np.ndarray, pos_ned_m: np.ndarray) -> tuple[float, float]:
    errors = []
    for time_us, pos in track:
        t = (time_us - t0_us) * 1e-6
        if 0.0 <= t <= t_s[-1]:
            planned = [np.interp(t, t_s, pos_ned_m[:, k]) for k in range(3)]
            errors.append(math.dist(pos, planned))
    errors = np.array(errors)
    return float(np.sqrt((errors ** 2).mean())), float(errors.max())


def fly_mission(plan, world_map, frames, home_ned_m, traj_ned) -> tuple[float, float]:
    loop = ClosedLoop(world_map, home_ned_m)
    store = MissionStore()
    store.replace(tuple(MissionItem(i.seq, i.frame, i.command, i.current, i.autocontinue, i.param1, i.param2,
                                   i.param3, i.param4, i.x, i.y, i.z) for i in plan.mission_items))
    executive = MissionExecutive(store, frames, loop.params)
    reached = []

    def setpoint_at(state, now_us, landed):
        setpoint = executive.setpoint(state, now_us, landed)
        reached.extend(executive.pop_reached())
        return setpoint

    loop.fly(setpoint_at, 20.0, done=lambda: 0 in reached)  # take off; the first leg starts now
    t0_us = loop.sim.time_us - COMMANDER_PERIOD_US
    track = loop.fly(setpoint_at, plan.trajectory.duration_s + 10.0, done=lambda: executive.complete)
    return tracking_errors(track, t0_us, plan.trajectory.t_s, traj_ned[0])


def fly_offboard(plan, world_map, frames, home_ned_m, traj_ned) -> tuple[float, float]:
    loop = ClosedLoop(world_map, home_ned_m)
    offboard = OffboardInput(1, 1, frames, loop.params)
    encoder, decoder = mavlink.MAVLink(None, srcSystem=245, srcComponent=190), mavlink.MAVLink(None)
    t_s, (pos, vel, acc) = plan.trajectory.t_s, traj_ned
    start_us = int(8e6)  # climb to the start and settle first

    def setpoint_at(state, now_us, landed):
        if now_us % STREAM_PERIOD_US == 0:
            t = max((now_us - start_us) * 1e-6, 0.0)
            sample = [[float(np.interp(t, t_s, series[:, k])) for k in range(3)] for series in (pos, vel, acc)]
            if t == 0.0:
                sample[1] = sample[2] = [0.0, 0.0, 0.0]
            msg = mavlink.MAVLink_set_position_target_local_ned_message(
                now_us // 1000,
                1,
                1,
                mavlink.MAV_FRAME_LOCAL_NED,
                2048 | 1024,
                *sample[0],
                *sample[1],
                *sample[2],
                0.0,
                0.0,
            )
            offboard.on_message(decoder.decode(bytearray(msg.pack(encoder))), now_us)
        return offboard.setpoint(state, now_us)

    track = loop.fly(setpoint_at, start_us * 1e-6 + t_s[-1] + 2.0)
    return tracking_errors(track, start_us, t_s, pos)


def tracking(map_path: Path, seed: int) -> dict[str, tuple[float, float]]:
    world_map = load_map(map_path)
    plan = plan_flight(
        world_map, world_map.start_enu_m, world_map.goal_enu_m, PlanOptions(seed=seed, max_iterations=1500)
    )
    home_ned_m = enu_to_ned(tuple(float(v) for v in plan.home_enu_m))
    frames = MissionFrames(LocalProjection(*DEFAULT_HOME), DEFAULT_HOME[2] - home_ned_m[2])
    to_ned = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # the sim.frames swap, batched
    traj = plan.trajectory
    traj_ned = (traj.pos_enu_m @ to_ned.T, traj.vel_enu_mps @ to_ned.T, traj.acc_enu_mps2 @ to_ned.T)
    assert np.allclose(traj_ned[0][0], enu_to_ned(tuple(traj.pos_enu_m[0])))
    return {
        "mission": fly_mission(plan, world_map, frames, home_ned_m, traj_ned),
        "offboard": fly_offboard(plan, world_map, frames, home_ned_m, traj_ned),
        "items": len(plan.mission_items), "duration_s": traj.duration_s,
    }


def results(instance: int, map_path: Path, seed: int, transfer_map: Path) -> tuple[list[tuple[str, str, str]], dict]:
    """The table rows (measure, value, target) and the JSON fields of both measurements."""
    times = transfer_times(instance, transfer_map)
    track = tracking(map_path, seed)
    rows = []
    for n, (up_s, down_s) in times.items():
        target = f"<= {TRANSFER_TARGET_S:g} s" if n == 1000 else ""
        rows += [(f"upload {n} items, speed-up 1", f"{up_s:.3f} s", target),
                 (f"download {n} items, speed-up 1", f"{down_s:.3f} s", target)]
    (m_rms, m_max), (o_rms, o_max) = track["mission"], track["offboard"]
    rows += [
        ("mission tracking RMS / max", f"{m_rms:.3f} / {m_max:.3f} m", ""),
        ("offboard tracking RMS / max", f"{o_rms:.3f} / {o_max:.3f} m", ""),
        (
            "mission / offboard, RMS and max",
            f"{m_rms / o_rms:.2f}, {m_max / o_max:.2f}",
            f"<= {TRACKING_RATIO_TARGET:g}",
        ),
    ]
    fields = {
        "transfer_s": {str(n): {"upload": up, "download": down} for n, (up, down) in times.items()},
        "tracking_m": {"mission": {"rms": m_rms, "max": m_max}, "offboard": {"rms": o_rms, "max": o_max}},
        "mission_over_offboard": {"rms": m_rms / o_rms, "max": m_max / o_max},
        "plan": {"map": str(map_path.relative_to(ROOT)) if map_path.is_relative_to(ROOT) else str(map_path),
                 "seed": seed, "items": track["items"], "duration_s": track["duration_s"]},
    }
    return rows, fields


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--instance", type=int, default=39)
    p.add_argument("--map", type=Path, default=ROOT / "maps" / "forest.txt")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--transfer-map", type=Path, default=ROOT / "maps" / "open.txt")
    args = p.parse_args()
    rows, fields = results(args.instance, args.map, args.seed, args.transfer_map)
    width = max(len(r[0]) for r in rows)
    print(f"{'measure':<{width}}  {'value':>16}  target")
    for name, value, target in rows:
        print(f"{name:<{width}}  {value:>16}  {target}")
    print(json.dumps(fields))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
