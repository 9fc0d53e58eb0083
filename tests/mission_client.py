"""A pymavlink client flying a mission on a real autopilot: upload with the ground station's own uploader,
commands with their ACK, and the vehicle's own messages only."""

import time

from pymavlink.dialects.v20 import common as mavlink

from gcs.link.mission_transfer import MissionUploader, Target
from sim.mavlink import MavResult, MissionItem

UPLOAD_TIMEOUT_S = 30.0
COMMAND_TIMEOUT_S = 5.0


def wall_us() -> int:
    return int(time.monotonic() * 1e6)


def from_vehicle(mav, ap, kinds: list[str], timeout_s: float):
    """The next message of one of `kinds` from the autopilot itself, or None after `timeout_s`."""
    msg = mav.recv_match(type=kinds, blocking=True, timeout=timeout_s)
    return msg if msg is not None and msg.get_srcSystem() == ap.system_id else None


def upload(mav, ap, items: list[MissionItem]) -> None:
    uploader = MissionUploader(items, Target(ap.system_id, 1, 245, 190))
    deadline = time.monotonic() + UPLOAD_TIMEOUT_S
    while not uploader.done and time.monotonic() < deadline:
        for msg in uploader.tick(wall_us()):
            mav.mav.send(msg)
        msg = from_vehicle(mav, ap, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 0.05)
        for reply in uploader.on_message(msg, wall_us()) if msg is not None else []:
            mav.mav.send(reply)
    assert uploader.succeeded, uploader.error


def command(mav, ap, cmd: int, *params: float) -> None:
    """COMMAND_LONG, asserted ACCEPTED."""
    mav.mav.command_long_send(ap.system_id, 1, cmd, 0, *params, *[0.0] * (7 - len(params)))
    deadline = time.monotonic() + COMMAND_TIMEOUT_S
    while time.monotonic() < deadline:
        ack = from_vehicle(mav, ap, ["COMMAND_ACK"], 0.5)
        if ack is not None and ack.command == cmd:
            assert ack.result == MavResult.ACCEPTED, (cmd, ack.result)
            return
    raise AssertionError(f"no COMMAND_ACK for {cmd}")


def is_armed(heartbeat) -> bool:
    return bool(heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
