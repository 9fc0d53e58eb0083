"""Run `treehop-link` as a real subprocess between a test's client and a real autopilot.

    with running_autopilot(60, MAP, START, speedup=10) as ap, running_link(ap, drop=20, jitter=25, seed=s) as link:
        client = LinkClient(link)      # sends to the relay, which forwards to the autopilot's API link
        ...

The relay listens on the port the autopilot's API link streams to by default (14540+I), so the
client's only path to the vehicle is through it; `link.stop()` returns its summary line.
"""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink.datagram import parse_datagram
from tests.autopilot_process import AutopilotProcess, enlarge_receive_buffer

READY_MARK = "treehop-link: "
RECEIVE_WAIT_S = 0.02  # wall seconds a wait_for blocks on the socket before it pokes again


@dataclass
class LinkProcess:
    proc: subprocess.Popen
    listen_port: int
    speedup: float
    stderr_path: Path

    def stderr(self) -> str:
        return self.stderr_path.read_text(errors="replace")

    def stop(self, timeout_s: float = 10.0) -> str:
        """SIGTERM, assert a clean exit; returns the summary line."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        self.proc.wait(timeout=timeout_s)
        assert self.proc.returncode == 0, f"treehop-link exited with {self.proc.returncode}: {self.stderr()}"
        return self.stderr().strip().splitlines()[-1]


def link_command(listen_port: int, to_port: int, drop: float, jitter: float, seed: int, speedup: float,
                 extra_args: Sequence[str] = ()) -> list[str]:
    return [sys.executable, "-m", "gcs.linksim", "--listen", f"127.0.0.1:{listen_port}", "--to", f"127.0.0.1:{to_port}",
            "--drop", f"{drop:g}", "--jitter", f"{jitter:g}", "--seed", str(seed), "--speedup", f"{speedup:g}",
            "--quiet", *extra_args]


@contextmanager
def running_link(ap: AutopilotProcess, drop: float = 20.0, jitter: float = 25.0, seed: int = 0,
                 extra_args: Sequence[str] = (), timeout_s: float = 10.0) -> Iterator[LinkProcess]:
    """LP(drop, jitter) in the autopilot's simulated time between 14540+I and its API link."""
    stderr_file = tempfile.NamedTemporaryFile(prefix="link-", suffix=".stderr", delete=False)
    command = link_command(ap.api_client_port, ap.api_port, drop, jitter, seed, ap.speedup, extra_args)
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=stderr_file)
    link = LinkProcess(proc, ap.api_client_port, ap.speedup, Path(stderr_file.name))
    try:
        deadline = time.monotonic() + timeout_s
        while READY_MARK not in link.stderr():
            if proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"treehop-link did not start: {link.stderr()}")
            time.sleep(0.02)
        yield link
    finally:
        stderr_file.close()
        if proc.poll() is None:
            link.stop()


class LinkClient:
    """A raw MAVLink client behind the relay: one datagram per message, every datagram parsed on its own.

    `sim_time_s` is the vehicle's simulated time as its telemetry last said (time_boot_ms), which
    the tests' deadlines use. Each message also carries `arrived_sim_s`, that time as of its own
    datagram: a batch read after the client was busy moves `sim_time_s` past messages that arrived
    early in it, so the time of an event is its message's `arrived_sim_s`. `stalled_s` is the longest
    a `wait_for` went between two reads of the socket, in simulated seconds (this process was slow).
    """

    def __init__(self, link: LinkProcess, source_system: int = 245, source_component: int = 190) -> None:
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind(("127.0.0.1", 0))
        enlarge_receive_buffer(self._sock)
        self._relay = ("127.0.0.1", link.listen_port)
        self._speedup = link.speedup
        self.stalled_s = 0.0
        self.mav = mavlink.MAVLink(None, srcSystem=source_system, srcComponent=source_component)
        self.sim_time_s = 0.0
        self._pending: deque[mavlink.MAVLink_message] = deque()

    def send(self, msg: mavlink.MAVLink_message) -> None:
        self._sock.sendto(msg.pack(self.mav), self._relay)

    def heartbeat(self) -> None:
        self.send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))

    def receive(self, timeout_s: float) -> list[mavlink.MAVLink_message]:
        """The messages of the datagrams that arrive within `timeout_s` (wall), at least one datagram's worth if any."""
        self._sock.settimeout(timeout_s)
        out = []
        try:
            while True:
                data = self._sock.recv(65535)
                for msg in parse_datagram(data)[0]:
                    stamp = getattr(msg, "time_boot_ms", None)
                    if stamp is not None:
                        self.sim_time_s = max(self.sim_time_s, stamp / 1e3)
                    msg.arrived_sim_s = self.sim_time_s
                    out.append(msg)
                self._sock.settimeout(0.0)
        except (TimeoutError, BlockingIOError):
            pass
        return out

    def wait_for(self, predicate, sim_timeout_s: float, wall_timeout_s: float = 60.0, poke=None):
        """The first message with predicate(msg) within `sim_timeout_s` of simulated time (None after it);
        `poke()` is called before each short wait (to resend a request)."""
        start_s = self.sim_time_s
        wall_deadline = time.monotonic() + wall_timeout_s
        read_at = time.monotonic()
        while time.monotonic() < wall_deadline:
            if poke is not None:
                poke()
            if not self._pending:
                now = time.monotonic()
                self.stalled_s = max(self.stalled_s, (now - read_at) * self._speedup)
                self._pending.extend(self.receive(RECEIVE_WAIT_S))
                read_at = time.monotonic()
            while self._pending:
                msg = self._pending.popleft()
                if predicate(msg):
                    return msg
            start_s = start_s or self.sim_time_s
            if start_s and self.sim_time_s - start_s > sim_timeout_s:
                return None
        raise AssertionError(f"no answer within {wall_timeout_s} s of wall time (the vehicle stopped talking?)")

    def close(self) -> None:
        self._sock.close()

