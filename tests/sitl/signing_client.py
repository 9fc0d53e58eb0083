"""A raw MAVLink client on an autopilot's API link for the signing tests: it sends exactly the bytes it is
given (signed, unsigned, MAVLink 1, forged) and reads what comes back, one datagram at a time."""

import os

os.environ["MAVLINK20"] = "1"

import re
import socket
import time
from collections.abc import Callable
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from autopilot.params import ParamStore, save_params_file
from sim.mavlink.datagram import parse_datagram
from sim.mavlink.signing import FrameSigner, SigningClock
from tests.autopilot_process import AutopilotProcess, enlarge_receive_buffer

CLIENT_SYSTEM, CLIENT_COMPONENT = 245, 190
ARM, DISARM = 1.0, 0.0


def params_file(path: Path, **values: float) -> Path:
    store = ParamStore.default()
    for name, value in values.items():
        store.set(name, value)
    save_params_file(store, path)
    return path


def exit_counters(stderr: str) -> dict[str, int]:
    """The exit line's signing counters, the rejections by reason under their Rejection values."""
    found = re.search(r"(\d+) authenticated, (\d+) unsigned allowed, (\d+) badsig, (\d+) rejected \(([^)]*)\)", stderr)
    assert found, stderr
    counts = dict(zip(("authenticated", "unsigned_allowed", "badsig", "rejected"), map(int, found.groups()[:4]),
                      strict=True))
    for part in found.group(5).split(", "):
        reason, _, count = part.rpartition(" ")
        counts[reason] = int(count)
    return counts


def signer(key: bytes | None, link_id: int = 0, wall_clock_s: Callable[[], float] = time.time,
           system: int = CLIENT_SYSTEM) -> FrameSigner:
    return FrameSigner(mavlink.MAVLink(None, srcSystem=system, srcComponent=CLIENT_COMPONENT), link_id,
                       SigningClock(wall_clock_s), key)


def arm_command(system_id: int, arm: float) -> mavlink.MAVLink_message:
    # p2 21196 forces: the test is about who may arm, not the pre-arm checks.
    return mavlink.MAVLink_command_long_message(system_id, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, arm, 21196,
                                                0, 0, 0, 0, 0)


class RawClient:
    """Binds the API link's client port (14540+I) and sends to the autopilot's 14580+I (or `dest_port`)."""

    def __init__(self, ap: AutopilotProcess, bind_port: int | None = None, dest_port: int | None = None) -> None:
        self.ap = ap
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", ap.api_client_port if bind_port is None else bind_port))
        enlarge_receive_buffer(self.sock)
        self.dest = ("127.0.0.1", ap.api_port if dest_port is None else dest_port)
        self.datagrams: list[bytes] = []

    def send(self, packet: bytes) -> None:
        self.sock.sendto(packet, self.dest)

    def messages(self, timeout_s: float) -> list[mavlink.MAVLink_message]:
        """Everything from the vehicle for `timeout_s` of wall time."""
        deadline = time.monotonic() + timeout_s
        out: list[mavlink.MAVLink_message] = []
        while (remaining := deadline - time.monotonic()) > 0:
            self.sock.settimeout(remaining)
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                break
            self.datagrams.append(data)
            out += [m for m in parse_datagram(data)[0] if m.get_srcSystem() == self.ap.system_id]
        return out

    def wait_for(self, accept: Callable[[mavlink.MAVLink_message], bool], timeout_s: float = 5.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for msg in self.messages(0.1):
                if accept(msg):
                    return msg
        return None

    def ack(self, packet: bytes, command: int = mavlink.MAV_CMD_COMPONENT_ARM_DISARM, timeout_s: float = 1.5):
        """Send a command frame; its ACK's result, or None when none came within timeout_s."""
        self.messages(0.0)
        self.send(packet)
        ack = self.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == command, timeout_s)
        return None if ack is None else ack.result

    def statustext(self, packet: bytes, contains: str, timeout_s: float = 3.0) -> str | None:
        self.send(packet)
        msg = self.wait_for(lambda m: m.get_type() == "STATUSTEXT" and contains in m.text, timeout_s)
        return None if msg is None else msg.text

    def armed(self) -> bool:
        hb = self.wait_for(lambda m: m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1)
        assert hb is not None, "no heartbeat"
        return bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def close(self) -> None:
        self.sock.close()
