"""The lossy link's decision core (pure): what happens to each datagram, given a seeded Generator and a clock.

A datagram handed to `LinkCore.submit(direction, data, now_us)` goes through what a radio link
does to it, in this order:

1. the bandwidth cap: it waits for the datagrams ahead of it to be transmitted (a FIFO at
   `bandwidth_bytes_per_s`); when the backlog ahead of it is more than MAX_BACKLOG_S long the
   radio's buffer is full and it is dropped ("overflow");
2. loss: dropped with probability `drop_pct` (it used its air time all the same);
3. latency: it arrives `delay_ms` +- uniform `jitter_ms` after its transmission (never before
   it); a jitter wider than the gap between datagrams reorders them, as netem does;
4. reordering: with probability `reorder_pct` it is held back `reorder_ms` more, so the
   datagrams behind it overtake it;
5. duplication: with probability `duplicate_pct` a second copy arrives, with its own latency.

`cut(from_us, until_us)` is an outage: every datagram submitted in that span is lost ("cut"), both
ways, as when a radio goes out of range. `due(now_us)` returns the deliveries whose time has come,
oldest first. Delays and the bandwidth
are in the vehicle's simulated time: with `speedup` N (the autopilot's --speedup) a 50 ms delay
is 50 / N ms on the clock that `now_us` reads, so LP(d, j) means the same to the vehicle at
any speed. Each direction draws from its own child of the Generator, a fixed number of numbers
per datagram, so one direction's traffic never changes the other's fate, and changing one
probability does not reshuffle the others.
"""

import heapq
import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

MAX_BACKLOG_S = 1.0
"""The longest queue (in transmission time) the bandwidth-capped link buffers before it drops."""
_DRAWS_PER_DATAGRAM = 5  # drop, latency, reorder, duplicate, the duplicate's latency


class Direction(IntEnum):
    UP = 0
    """From the ground (whoever talks to the listening port) to the vehicle (--to)."""
    DOWN = 1
    """From the vehicle to the ground."""


@dataclass(frozen=True, slots=True)
class Impairment:
    """What one direction of the link does to datagrams; times and the bandwidth in simulated time."""

    drop_pct: float = 0.0
    delay_ms: float = 50.0
    jitter_ms: float = 0.0
    duplicate_pct: float = 0.0
    reorder_pct: float = 0.0
    reorder_ms: float = 30.0
    bandwidth_bytes_per_s: float | None = None

    def problem(self) -> str | None:
        """Why these values cannot describe a link, or None."""
        for name in ("drop_pct", "duplicate_pct", "reorder_pct"):
            value = getattr(self, name)
            if not 0.0 <= value <= 100.0:
                return f"{name.removesuffix('_pct')} {value:g}% is outside [0, 100]"
        for name in ("delay_ms", "jitter_ms", "reorder_ms"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                return f"{name.removesuffix('_ms')} {value:g} ms must be a finite number >= 0"
        bandwidth = self.bandwidth_bytes_per_s
        if bandwidth is not None and not (math.isfinite(bandwidth) and bandwidth > 0.0):
            return f"bandwidth {bandwidth:g} bytes/s must be a finite number > 0"
        return None


def lossy(drop_pct: float, jitter_ms: float) -> Impairment:
    """LP(d, j): d% loss, 50 ms +- j ms latency."""
    return Impairment(drop_pct=drop_pct, delay_ms=50.0, jitter_ms=jitter_ms)


@dataclass(slots=True)
class DirectionCounts:
    """What one direction did to its datagrams so far."""

    received: int = 0
    delivered: int = 0
    dropped: int = 0
    overflowed: int = 0
    duplicated: int = 0
    reordered: int = 0
    cut: int = 0
    bytes_received: int = 0
    bytes_delivered: int = 0


@dataclass(frozen=True, slots=True)
class Delivery:
    due_us: int
    direction: Direction
    data: bytes


@dataclass(slots=True)
class _Lane:
    impairment: Impairment
    rng: np.random.Generator
    counts: DirectionCounts = field(default_factory=DirectionCounts)
    busy_until_us: float = 0.0


class LinkCore:
    """The seeded decision core; see the module docstring. `now_us` is any monotonic microsecond clock."""

    def __init__(self, up: Impairment, down: Impairment, rng: np.random.Generator, speedup: float = 1.0) -> None:
        for name, impairment in (("up", up), ("down", down)):
            problem = impairment.problem()
            if problem is not None:
                raise ValueError(f"{name}link: {problem}")
        if not (math.isfinite(speedup) and speedup > 0.0):
            raise ValueError(f"speed-up {speedup:g} must be a finite number > 0")
        up_rng, down_rng = rng.spawn(2)
        self._lanes = (_Lane(up, up_rng), _Lane(down, down_rng))
        self._us_per_sim_ms = 1000.0 / speedup
        self._speedup = speedup
        self._queue: list[tuple[int, int, Direction, bytes]] = []
        self._order = 0
        self._outage_us = (0, 0)

    def counts(self, direction: Direction) -> DirectionCounts:
        return self._lanes[direction].counts

    @property
    def queued(self) -> int:
        """Datagrams on their way (scheduled, not yet due)."""
        return len(self._queue)

    def cut(self, from_us: int, until_us: int) -> None:
        """An outage over [from_us, until_us) on the `now_us` clock (one assignment: safe from another thread)."""
        self._outage_us = (from_us, until_us)

    def submit(self, direction: Direction, data: bytes, now_us: int) -> None:
        """Decide the fate of one datagram that arrived at `now_us`."""
        lane = self._lanes[direction]
        spec, counts = lane.impairment, lane.counts
        u_drop, u_latency, u_reorder, u_duplicate, u_duplicate_latency = lane.rng.random(_DRAWS_PER_DATAGRAM)
        counts.received += 1
        counts.bytes_received += len(data)
        cut_from_us, cut_until_us = self._outage_us
        if cut_from_us <= now_us < cut_until_us:
            counts.cut += 1
            return
        sent_us = self._transmitted_us(lane, len(data), now_us)
        if sent_us is None:
            counts.overflowed += 1
            return
        if u_drop * 100.0 < spec.drop_pct:
            counts.dropped += 1
            return
        hold_ms = 0.0
        if u_reorder * 100.0 < spec.reorder_pct:
            counts.reordered += 1
            hold_ms = spec.reorder_ms
        self._schedule(sent_us + self._latency_us(spec, u_latency, hold_ms), direction, data)
        if u_duplicate * 100.0 < spec.duplicate_pct:
            counts.duplicated += 1
            self._schedule(sent_us + self._latency_us(spec, u_duplicate_latency, 0.0), direction, data)

    def due(self, now_us: int) -> list[Delivery]:
        """Every delivery due at or before `now_us`, in the order they are due."""
        out = []
        queue = self._queue
        while queue and queue[0][0] <= now_us:
            due_us, _, direction, data = heapq.heappop(queue)
            counts = self._lanes[direction].counts
            counts.delivered += 1
            counts.bytes_delivered += len(data)
            out.append(Delivery(due_us, direction, data))
        return out

    def next_due_us(self) -> int | None:
        return self._queue[0][0] if self._queue else None

    def _transmitted_us(self, lane: _Lane, size_bytes: int, now_us: int) -> float | None:
        """When the datagram has left the sender, or None when the link's buffer is full."""
        bandwidth = lane.impairment.bandwidth_bytes_per_s
        if bandwidth is None:
            return float(now_us)
        start_us = max(float(now_us), lane.busy_until_us)
        if start_us - now_us > MAX_BACKLOG_S * 1e6 / self._speedup:
            return None
        lane.busy_until_us = start_us + size_bytes / bandwidth * 1e6 / self._speedup
        return lane.busy_until_us

    def _latency_us(self, spec: Impairment, u: float, hold_ms: float) -> float:
        latency_ms = max(0.0, spec.delay_ms + (2.0 * u - 1.0) * spec.jitter_ms) + hold_ms
        return latency_ms * self._us_per_sim_ms

    def _schedule(self, due_us: float, direction: Direction, data: bytes) -> None:
        self._order += 1
        heapq.heappush(self._queue, (math.ceil(due_us), self._order, direction, data))
