"""The lossy link's socket loop: one UDP socket between the ground and the vehicle, driven by LinkCore.

The relay binds `listen` and treats datagrams by their sender: those from `to` (the vehicle)
go DOWN to every ground peer heard so far (up to MAX_GROUND_PEERS, the oldest forgotten first),
all others go UP to `to`, sent from the same socket. So the vehicle sees the relay as one peer;
when the relay sits on the port the autopilot streams to by default (14550 for its GCS link,
14540+I for its API link) the vehicle has no second, unimpaired path to the ground. Datagrams
are relayed as bytes; nothing is parsed.

In-process use (a ground station starting its own lossy link):

    relay = Relay(options)                     # binds now: UserError if the port is taken
    thread = threading.Thread(target=relay.serve, args=(stop_event,), daemon=True); thread.start()
    ...; stop_event.set(); thread.join(); relay.close()

`run_link(options, stop_event, on_status)` does the same on the calling thread.
"""

import argparse
import math
import select
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gcs.linksim.core import Direction, DirectionCounts, Impairment, LinkCore
from sim.errors import UserError

Address = tuple[str, int]

MAX_GROUND_PEERS = 8
RECEIVE_BUFFER_BYTES = 8 * 1024 * 1024
STATUS_PERIOD_S = 0.25
_MAX_DATAGRAM_BYTES = 65535
_MAX_READS_PER_WAKE = 256  # a flood on one side still lets due deliveries go out
_IDLE_WAIT_S = 0.05


@dataclass(frozen=True, slots=True)
class LinkOptions:
    """Everything one relay needs. `speedup` is the vehicle's, so the impairments hold in its simulated time."""

    listen: Address
    to: Address
    up: Impairment
    down: Impairment
    seed: int = 0
    speedup: float = 1.0


@dataclass(frozen=True, slots=True)
class LinkStatus:
    """The relay's counters at one moment."""

    up: DirectionCounts
    down: DirectionCounts
    in_flight: int
    ground_peers: int
    unroutable: int
    """Datagrams from the vehicle while no ground peer had spoken yet (there is nowhere to send them)."""
    late_ms: float = 0.0
    """The most a delivery went out after it was due, in the vehicle's simulated ms: the relay itself stalled
    (a busy machine), which adds that much to the link's delay. At speed-up 10, 50 ms of wall time is 500 ms."""


@dataclass(frozen=True, slots=True)
class Outage:
    """`--outage AT,FOR` (treehop-link) and `--link-outage AT,FOR` (fly): seconds of simulated time."""

    at_s: float
    for_s: float

    @staticmethod
    def parse(text: str) -> "Outage":
        """An argparse type: ArgumentTypeError (one line, status 2) for what is not AT,FOR."""
        parts = text.split(",")
        try:
            at_s, for_s = (float(p) for p in parts)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected AT,FOR in seconds, e.g. 5,12") from None
        if not (math.isfinite(at_s) and math.isfinite(for_s) and at_s >= 0.0 and for_s > 0.0):
            raise argparse.ArgumentTypeError(f"{text!r}: AT must be >= 0 and FOR > 0 seconds")
        return Outage(at_s, for_s)


def resolve(address: Address, what: str) -> Address:
    """HOST:PORT with HOST resolved to an IPv4 address, as recvfrom reports senders."""
    host, port = address
    try:
        return socket.gethostbyname(host), port
    except OSError:
        raise UserError(f"{what} {host}:{port}: cannot resolve {host!r}; give an IPv4 address or a host name") from None


class Relay:
    """A bound relay socket; `serve(stop)` runs the loop until `stop` is set."""

    def __init__(self, options: LinkOptions, clock_us: Callable[[], int] = lambda: time.monotonic_ns() // 1000) -> None:
        self.options = options
        self._to = resolve(options.to, "--to")
        self._clock_us = clock_us
        try:
            self.core = LinkCore(options.up, options.down, np.random.default_rng(options.seed), options.speedup)
        except ValueError as exc:
            raise UserError(str(exc)) from None
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind(options.listen)
        except OSError as exc:
            self._sock.close()
            host, port = options.listen
            raise UserError(f"--listen {host}:{port}: UDP port not available ({exc.strerror}); "
                            "stop what uses it or choose another port") from None
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        self._sock.setblocking(False)
        self._ground: list[Address] = []
        self._unroutable = 0
        self._late_us = 0
        self.send_errors = 0

    @property
    def port(self) -> int:
        """The bound port (useful when `listen` asked for port 0)."""
        return self._sock.getsockname()[1]

    def status(self) -> LinkStatus:
        core = self.core
        return LinkStatus(core.counts(Direction.UP), core.counts(Direction.DOWN), core.queued, len(self._ground),
                          self._unroutable, self._late_us * self.options.speedup / 1e3)

    def serve(self, stop: threading.Event, on_status: Callable[[LinkStatus], None] | None = None) -> None:
        """Relay until `stop` is set; `on_status` is called at most every STATUS_PERIOD_S."""
        next_status_us = 0
        while not stop.is_set():
            now_us = self._clock_us()
            self._deliver(now_us)
            next_due = self.core.next_due_us()
            wait_s = _IDLE_WAIT_S if next_due is None else min(_IDLE_WAIT_S, max(0.0, (next_due - now_us) / 1e6))
            if select.select([self._sock], [], [], wait_s)[0]:
                self._receive()
            if on_status is not None and now_us >= next_status_us:
                next_status_us = now_us + int(STATUS_PERIOD_S * 1e6)
                on_status(self.status())

    def outage(self, sim_s: float, after_sim_s: float = 0.0) -> None:
        """Lose everything, both ways, for `sim_s` seconds of the vehicle's simulated time, `after_sim_s` from now."""
        wall_us_per_sim_s = 1e6 / self.options.speedup
        from_us = self._clock_us() + int(after_sim_s * wall_us_per_sim_s)
        self.core.cut(from_us, from_us + int(sim_s * wall_us_per_sim_s))

    def close(self) -> None:
        self._sock.close()

    def _receive(self) -> None:
        for _ in range(_MAX_READS_PER_WAKE):
            try:
                data, sender = self._sock.recvfrom(_MAX_DATAGRAM_BYTES)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # an ICMP error from an earlier send; the socket stays usable
                continue
            if sender == self._to:
                if not self._ground:
                    self._unroutable += 1
                    continue
                direction = Direction.DOWN
            else:
                self._learn(sender)
                direction = Direction.UP
            self.core.submit(direction, data, self._clock_us())

    def _deliver(self, now_us: int) -> None:
        for delivery in self.core.due(now_us):
            self._late_us = max(self._late_us, now_us - delivery.due_us)
            targets = (self._to,) if delivery.direction is Direction.UP else tuple(self._ground)
            for target in targets:
                try:
                    self._sock.sendto(delivery.data, target)
                except OSError:
                    self.send_errors += 1

    def _learn(self, sender: Address) -> None:
        if sender in self._ground:
            return
        if len(self._ground) >= MAX_GROUND_PEERS:
            del self._ground[0]
        self._ground.append(sender)


def run_link(options: LinkOptions, stop: threading.Event,
             on_status: Callable[[LinkStatus], None] | None = None) -> LinkStatus:
    """Bind, relay until `stop` is set, close; returns the final counts. UserError for a bad option or a taken port."""
    relay = Relay(options)
    try:
        relay.serve(stop, on_status)
        return relay.status()
    finally:
        relay.close()


def describe(options: LinkOptions, port: int) -> str:
    """One line: the relay's ports (`port` the bound one) and what it does to each direction."""
    def side(spec: Impairment) -> str:
        parts = [f"drop {spec.drop_pct:g}%", f"delay {spec.delay_ms:g}+-{spec.jitter_ms:g} ms"]
        if spec.duplicate_pct:
            parts.append(f"dup {spec.duplicate_pct:g}%")
        if spec.reorder_pct:
            parts.append(f"reorder {spec.reorder_pct:g}% by {spec.reorder_ms:g} ms")
        if spec.bandwidth_bytes_per_s is not None:
            parts.append(f"{spec.bandwidth_bytes_per_s:g} B/s")
        return ", ".join(parts)

    host = options.listen[0]
    speed = "" if math.isclose(options.speedup, 1.0) else f", times in simulated time at x{options.speedup:g}"
    return (f"{host}:{port} <-> {options.to[0]}:{options.to[1]}, seed {options.seed}{speed}; "
            f"up: {side(options.up)}; down: {side(options.down)}")
