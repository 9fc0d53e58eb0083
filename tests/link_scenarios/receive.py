"""The receive path under attack (reliability.md section 7, numbers 16, 17 and 19): fuzzing and floods.

`fuzz_frames` makes datagrams for every message id the autopilot handles: valid-CRC frames with
random payloads (aimed at the vehicle most of the time), the same with NaN/Inf in every float
field, and mutated frames (truncated, wrong length byte, bit flips, concatenated, random junk).
`Watch` reads the API link on a thread and measures what the attack did: simulated time against
wall time, heartbeat gaps, command ACK latency. Both run against a real autopilot process.
"""

import math
import socket
import statistics
import threading
import time
from collections.abc import Iterator

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from tests.autopilot_process import AutopilotProcess, in_process_vehicle, mavlink_client

M = mavlink
FUZZ_SOURCE = (201, 1)
_SPECIAL_FLOATS = (math.nan, math.inf, -math.inf, 3.4e38, -0.0)


def handled_message_ids() -> list[int]:
    """Every message id the autopilot acts on (its receiver's handler table and protocol message sets)."""
    return sorted(in_process_vehicle().receiver.handled_ids())


def _random_message(rng: np.random.Generator, msg_id: int, target_system: int) -> M.MAVLink_message:
    """A message of that id decoded from random payload bytes (valid CRC), aimed at `target_system` 3 times in 4."""
    cls = M.mavlink_map[msg_id]
    encoder = M.MAVLink(None, *FUZZ_SOURCE)
    payload = rng.bytes(cls.unpacker.size)
    header = bytes([M.PROTOCOL_MARKER_V2, len(payload), 0, 0, 0, *FUZZ_SOURCE]) + msg_id.to_bytes(3, "little")
    crc = M.x25crc(header[1:] + payload)
    crc.accumulate(bytes([cls.crc_extra]))
    msg = encoder.decode(bytearray(header + payload + crc.crc.to_bytes(2, "little")))
    if hasattr(msg, "target_system") and rng.random() < 0.75:
        msg.target_system = target_system
        if hasattr(msg, "target_component"):
            msg.target_component = int(rng.choice([0, 1]))
    return msg


def fuzz_frames(rng: np.random.Generator, msg_ids: list[int], target_system: int) -> Iterator[bytes]:
    """An endless stream of hostile datagrams (see the module docstring)."""
    encoder = M.MAVLink(None, *FUZZ_SOURCE)
    while True:
        msg = _random_message(rng, int(rng.choice(msg_ids)), target_system)
        kind = rng.random()
        if kind < 0.25:
            for name in msg.fieldnames:
                if isinstance(getattr(msg, name), float) and rng.random() < 0.5:
                    setattr(msg, name, float(rng.choice(_SPECIAL_FLOATS)))
        frame = bytes(msg.pack(encoder))
        if kind < 0.5:
            yield frame
        elif kind < 0.6:
            yield frame[: int(rng.integers(1, len(frame)))]                      # truncated
        elif kind < 0.7:
            yield frame[:1] + bytes([int(rng.integers(256))]) + frame[2:]       # wrong length byte
        elif kind < 0.85:
            flipped = bytearray(frame)
            for _ in range(int(rng.integers(1, 4))):
                flipped[int(rng.integers(len(flipped)))] ^= 1 << int(rng.integers(8))
            yield bytes(flipped)                                                # bit flips
        elif kind < 0.95:
            yield frame + frame[: int(rng.integers(len(frame)))] + frame        # a frame, a fragment, a frame
        else:
            yield rng.bytes(int(rng.integers(1, 600)))                          # junk


def junk_datagrams(rng: np.random.Generator, count: int) -> list[bytes]:
    """Irrelevant or malformed traffic for a flood: bad-CRC frames, unhandled messages, random bytes."""
    encoder = M.MAVLink(None, *FUZZ_SOURCE)
    unhandled = M.MAVLink_debug_vect_message(b"junk", 0, 1.0, 2.0, 3.0).pack(encoder)
    out = []
    for i in range(count):
        if i % 3 == 0:
            out.append(bytes(unhandled))
        elif i % 3 == 1:
            out.append(bytes(unhandled[:-1]) + bytes([unhandled[-1] ^ 0xFF]))
        else:
            out.append(rng.bytes(int(rng.integers(8, 64))))
    return out


class Watch(threading.Thread):
    """Reads the API link: (wall, simulated) pairs from ATTITUDE, heartbeat arrivals (with how long the machine had
    kept the autopilot waiting for a CPU by then), COMMAND_ACK arrivals."""

    def __init__(self, ap: AutopilotProcess) -> None:
        super().__init__(daemon=True)
        self.mav = mavlink_client(ap)
        self.system_id = ap.system_id
        self._schedstat = f"/proc/{ap.proc.pid}/schedstat"
        self.clock: list[tuple[float, float]] = []
        self.heartbeats: list[tuple[float, float]] = []
        self.acks: list[tuple[float, int]] = []
        self.running = True

    def run(self) -> None:
        while self.running:
            msg = self.mav.recv_match(blocking=True, timeout=0.1)
            if msg is None or msg.get_srcSystem() != self.system_id:
                continue
            now = time.perf_counter()
            kind = msg.get_type()
            if kind == "ATTITUDE":
                self.clock.append((now, msg.time_boot_ms / 1e3))
            elif kind == "HEARTBEAT":
                self.heartbeats.append((now, self._waited_s()))
            elif kind == "COMMAND_ACK":
                self.acks.append((now, msg.command))

    def command_latency_s(self, command: int, timeout_s: float = 2.0) -> float | None:
        """Send a harmless command (its own datagram) and wait for its ACK; None when none came."""
        before = len(self.acks)
        sent = time.perf_counter()
        self.mav.mav.command_long_send(self.system_id, 1, command, 0, 0, 0, 0, 0, 0, 0, 0)
        while time.perf_counter() - sent < timeout_s:
            for arrived, acked in self.acks[before:]:
                if acked == command:
                    return arrived - sent
            time.sleep(0.002)
        return None

    def stop(self) -> None:
        self.running = False
        self.join(timeout=2)
        self.mav.close()

    def rate(self, since: float, speedup: float) -> float:
        """Simulated seconds per wall second over the ATTITUDEs after `since`, divided by the speed-up."""
        points = [(w, s) for w, s in self.clock if w >= since]
        wall, sim = zip(*points, strict=True)
        return statistics.linear_regression(wall, sim).slope / speedup

    def heartbeat_gap_s(self, since: float) -> tuple[float, float]:
        """The longest wall-clock gap between heartbeats after `since`, and how much of it the autopilot spent
        waiting for a CPU (ready to run, the machine busy elsewhere), so a failure tells a stalled machine from
        a stalled loop."""
        beats = [beat for beat in self.heartbeats if beat[0] >= since]
        if len(beats) < 2:
            return math.inf, 0.0
        gaps = [(after - before, waited_after - waited_before)
                for (before, waited_before), (after, waited_after) in zip(beats, beats[1:], strict=False)]
        return max(gaps)

    def _waited_s(self) -> float:
        """The autopilot's total time on the run queue in seconds (Linux schedstat); 0 where there is none."""
        try:
            with open(self._schedstat) as stats:
                return int(stats.read().split()[1]) * 1e-9
        except (OSError, IndexError, ValueError):
            return 0.0


def attack(ap: AutopilotProcess, datagrams: Iterator[bytes], per_s: float, seconds: float,
           check_every_s: float = 0.5) -> dict:
    """Send `datagrams` at `per_s` for `seconds` of wall time, with a valid command in its own datagram every
    `check_every_s`; returns the figures (rate, heartbeat gap, ACK share and p99 latency, datagrams sent)."""
    watch = Watch(ap)
    watch.start()
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    target = ("127.0.0.1", ap.api_port)
    latencies: list[float | None] = []
    sent = 0
    try:
        time.sleep(0.5)
        began = next_check = time.perf_counter()
        while (now := time.perf_counter()) - began < seconds:
            due = int((now - began) * per_s) - sent
            for _ in range(max(0, due)):
                try:
                    sender.sendto(next(datagrams), target)
                except OSError:  # the kernel's buffer is full: the flood is as fast as it gets
                    break
                sent += 1
            if now >= next_check:
                next_check = now + check_every_s
                latencies.append(watch.command_latency_s(M.MAV_CMD_REQUEST_PROTOCOL_VERSION))
            else:
                time.sleep(0.001)
        assert ap.proc.poll() is None, f"the autopilot died: {ap.stderr()}"
        after = watch.command_latency_s(M.MAV_CMD_REQUEST_PROTOCOL_VERSION, timeout_s=5.0)
        assert after is not None, "no COMMAND_ACK after the attack"
        answered = sorted(x for x in latencies if x is not None)
        gap_s, waited_s = watch.heartbeat_gap_s(began)
        figures = {
            "datagrams": sent, "per_s": round(sent / seconds),
            "rate": round(watch.rate(began, ap.speedup), 4),
            "heartbeat_gap_s": round(gap_s * ap.speedup, 3),
            "gap_waiting_for_cpu_s": round(waited_s * ap.speedup, 3),
            "acks": f"{len(answered)}/{len(latencies)}",
            "ack_p99_ms": round(_p99(answered) * 1e3, 1) if answered else None,
        }
    finally:
        sender.close()
        watch.stop()
    return figures


def _p99(sorted_values: list[float]) -> float:
    return sorted_values[min(len(sorted_values) - 1, int(0.99 * len(sorted_values)))]
