"""Run `treehop-autopilot` as a real subprocess for sitl and compat tests.

    from tests.autopilot_process import running_autopilot, mavlink_client

    with running_autopilot(instance=3, map_path=MAP, start_enu_m=(2.0, 2.0, 1.0), speedup=20,
                           run_dir=tmp_path) as ap:   # map_path=None, start_enu_m=None: the default world
        mav = mavlink_client(ap)                  # pymavlink on the API link (udpin 14540+I, ids 245/190)
        ...
    # leaving the block sends SIGTERM and asserts a clean exit (status 0) within the timeout

`start_autopilot` returns once a HEARTBEAT from system I+1 arrived on the API port 14540+I,
then frees that port so the test's own client (pymavlink, MAVSDK) can bind it.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from sim.clock import SPEEDUP_MAX
from sim.mavlink import px4_ports
from tests.udp_ports import claim_instance

ORIGIN_AT_DEFAULT_HOME = ("--origin", "47.397742,8.545594,488")
"""Extra autopilot arguments for a test that encodes positions with the map's ENU origin at PX4's default home
(the autopilot's own default puts the map's start there instead)."""


@dataclass
class AutopilotProcess:
    """A started autopilot: its Popen, instance, ports and (optional) run folder."""

    proc: subprocess.Popen
    instance: int
    run_dir: Path | None
    speedup: float
    stderr_path: Path
    stopped: bool = field(default=False)
    clients: list = field(default_factory=list)
    """The mavlink_client connections made on it: closed with it, so a failed test leaves no port bound."""

    @property
    def system_id(self) -> int:
        return self.instance + 1

    @property
    def api_client_port(self) -> int:
        """Where the autopilot sends API-link telemetry (a client binds it: udpin)."""
        return px4_ports(self.instance).api_remote

    @property
    def api_port(self) -> int:
        """The autopilot's own API-link port (a client may also send to it: udpout)."""
        return px4_ports(self.instance).api_bind

    @property
    def gcs_port(self) -> int:
        return px4_ports(self.instance).gcs_bind

    def stderr(self) -> str:
        return self.stderr_path.read_text(errors="replace")

    def stop(self, timeout_s: float = 15.0) -> str:
        """SIGTERM, wait for exit, assert status 0; returns what it wrote to stderr."""
        if not self.stopped:
            self.stopped = True
            if self.proc.poll() is None:
                self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                raise AssertionError(f"autopilot instance {self.instance} ignored SIGTERM for {timeout_s} s") from None
        assert self.proc.returncode == 0, f"autopilot exited with {self.proc.returncode}: {self.stderr()}"
        return self.stderr()


def autopilot_command(instance: int, map_path: Path | None, start_enu_m: Sequence[float] | None, speedup: float,
                      run_dir: Path | None = None, extra_args: Sequence[str] = (), vehicles: int = 1) -> list[str]:
    """The command line; map_path None flies the default world (no --map), start_enu_m None the map's start;
    `vehicles` > 1 hosts instances instance..instance+vehicles-1 in the one process (--vehicles)."""
    for hosted in range(instance, instance + vehicles):
        claim_instance(hosted)
    speed = "max" if speedup == SPEEDUP_MAX else f"{speedup:g}"
    cmd = [sys.executable, "-m", "autopilot", "--instance", str(instance), "--speedup", speed]
    if vehicles != 1:
        cmd += ["--vehicles", str(vehicles)]
    if map_path is not None:
        cmd += ["--map", str(map_path)]
    if start_enu_m is not None:
        cmd += ["--start", ",".join(f"{v:g}" for v in start_enu_m)]
    if run_dir is not None:
        cmd += ["--run-dir", str(run_dir)]
    return cmd + list(extra_args)


def start_autopilot(instance: int, map_path: Path | None, start_enu_m: Sequence[float] | None,
                    speedup: float = 20.0, run_dir: Path | None = None, extra_args: Sequence[str] = (),
                    timeout_s: float = 20.0, vehicles: int = 1) -> AutopilotProcess:
    """Start the autopilot and wait (bounded) for its first heartbeat on the API port (the first instance's)."""
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    listener.bind(("127.0.0.1", px4_ports(instance).api_remote))
    stderr_file = tempfile.NamedTemporaryFile(prefix=f"autopilot{instance}-", suffix=".stderr", delete=False)
    proc = subprocess.Popen(autopilot_command(instance, map_path, start_enu_m, speedup, run_dir, extra_args, vehicles),
                            stdout=subprocess.DEVNULL, stderr=stderr_file, env={**os.environ, "CI": "true"})
    ap = AutopilotProcess(proc, instance, run_dir, speedup, Path(stderr_file.name))
    try:
        _wait_for_heartbeat(listener, ap, timeout_s)
    except BaseException:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        raise
    finally:
        listener.close()
        stderr_file.close()
    return ap


def _wait_for_heartbeat(sock: socket.socket, ap: AutopilotProcess, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if ap.proc.poll() is not None:
            raise AssertionError(f"autopilot exited with {ap.proc.returncode} before its first heartbeat: "
                                 f"{ap.stderr()}")
        sock.settimeout(0.2)
        try:
            data = sock.recv(65535)
        except TimeoutError:
            continue
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        for msg in parser.parse_buffer(data) or []:
            if msg.get_msgId() == mavlink.MAVLINK_MSG_ID_HEARTBEAT and msg.get_srcSystem() == ap.system_id:
                return
    raise AssertionError(f"no heartbeat from autopilot instance {ap.instance} within {timeout_s} s: {ap.stderr()}")


@contextmanager
def running_autopilot(instance: int, map_path: Path | None, start_enu_m: Sequence[float] | None, speedup: float = 20.0,
                      run_dir: Path | None = None, extra_args: Sequence[str] = (),
                      vehicles: int = 1) -> Iterator[AutopilotProcess]:
    """start_autopilot, then stop() (clean exit asserted) when the block ends, even on failure."""
    ap = start_autopilot(instance, map_path, start_enu_m, speedup, run_dir, extra_args, vehicles=vehicles)
    try:
        yield ap
    finally:
        for client in ap.clients:
            client.close()
        if ap.proc.poll() is None or not ap.stopped:
            ap.stop()


def mavlink_client(ap: AutopilotProcess, source_system: int = 245, source_component: int = 190,
                   instance: int | None = None):
    """A pymavlink connection on the API link (binds 14540+I), with MAVSDK's default ids; `instance`: another
    instance the process hosts (--vehicles), default its first."""
    from pymavlink import mavutil

    port = ap.api_client_port if instance is None else px4_ports(instance).api_remote
    connection = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=source_system,
                                            source_component=source_component, dialect="common")
    enlarge_receive_buffer(connection.port)
    ap.clients.append(connection)
    return connection


def enlarge_receive_buffer(sock: socket.socket) -> None:
    """At speed-up 20 the API link sends ~6500 messages per wall second; a Python reader on a loaded
    machine falls behind for a moment, and the default buffer would drop what it has not read yet."""
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)


def in_process_vehicle(instance: int = 0, spawn_ned_m: tuple[float, float, float] = (0.0, 0.0, -0.1),
                       retransmit_window_us: int = 3_000_000, world=None, sensor_noise: float = 0.0,
                       seed: int = 0, flight_area=None):
    """The same Vehicle the process runs, for protocol tests driven by a fake clock.

    `world` is a sim.world World or WorldMap (None: an open floor); the vehicle settles on the
    surface below `spawn_ned_m`. `sensor_noise` is TH_SENS_NOISE: 0 (noise-free sensors, so the
    estimate follows the truth closely and flight assertions can be tight) unless a test is about noise.
    `flight_area` (an autopilot.flight_area.FlightArea, None: no check) is where position targets may lie.
    """
    from autopilot.params import ParamStore
    from autopilot.telemetry.streams import GCS_RATES_HZ, ONBOARD_RATES_HZ
    from autopilot.vehicle import Vehicle
    from sim.geodesy import DEFAULT_HOME, LocalProjection
    from sim.quadrotor import QuadrotorSim, load_vehicle

    vehicle = load_vehicle()
    store = ParamStore.default(vehicle)
    store.set("TH_SENS_NOISE", sensor_noise)
    sim = QuadrotorSim(vehicle, world, spawn_ned_m)
    return Vehicle(sim, store, LocalProjection(*DEFAULT_HOME), instance + 1, [GCS_RATES_HZ, ONBOARD_RATES_HZ],
                   ceiling_down_m=-50.0, retransmit_window_us=retransmit_window_us, seed=seed,
                   flight_area=flight_area)


def pin_health(vehicle, health) -> None:
    """From now on the commander reads `health` (an autopilot.health_inputs.HealthInputs): the vehicle still
    computes its own each tick (battery, estimator, failure detector), then it is replaced by this one."""
    own_update = vehicle.vehicle_health.update

    def update(*args, **kwargs):
        own_update(*args, **kwargs)
        vehicle.vehicle_health.inputs = health

    vehicle.vehicle_health.update = update
    vehicle.vehicle_health.inputs = health


def over_the_wire(msg, source_system: int = 245, source_component: int = 190):
    """`msg` packed as a client would send it and decoded as the autopilot's link decodes it."""
    from sim.mavlink.datagram import parse_datagram

    encoder = mavlink.MAVLink(None, srcSystem=source_system, srcComponent=source_component)
    (decoded,), bad = parse_datagram(msg.pack(encoder))
    assert not bad
    return decoded


def send_command(mav, system_id: int, command_id: int, *params: float, timeout_s: float = 3.0):
    """COMMAND_LONG to (system_id, 1), unset params NaN as MAVSDK sends them.

    Returns (its COMMAND_ACK, every other message that arrived before it), so a reply sent
    ahead of the ACK (AUTOPILOT_VERSION, MESSAGE_INTERVAL) is not lost to recv_match.
    """
    p = list(params) + [float("nan")] * (7 - len(params))
    mav.mav.command_long_send(system_id, 1, command_id, 0, *p)
    seen = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = mav.recv_match(blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "COMMAND_ACK" and msg.command == command_id:
            return msg, seen
        seen.append(msg)
    raise AssertionError(f"no COMMAND_ACK for command {command_id} within {timeout_s} s")
