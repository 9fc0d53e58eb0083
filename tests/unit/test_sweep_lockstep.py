"""The lockstep link: simulated time moves only while the ground station waits, replies come back through
real MAVLink frames, and the same vehicle gives the same bytes every time."""

import math

import pytest

from sim.mavlink import MavCmd, MavResult, mavlink
from sim.quadrotor import PHYSICS_DT_US
from sim.world import load_map, resolve_endpoint
from sweep.config import load_sweep
from sweep.flight import SYSTEM_ID, build_vehicle
from sweep.lockstep import LockstepConnection
from tests.conftest import PROJECT_ROOT

pytestmark = pytest.mark.unit

TINY = PROJECT_ROOT / "tests" / "fixtures" / "sweep" / "tiny.toml"


def connection() -> LockstepConnection:
    job = load_sweep(TINY).jobs[0]
    world_map = load_map(job.map_path)
    return LockstepConnection(build_vehicle(job, world_map, resolve_endpoint(world_map, None, "start")))


def test_time_moves_only_in_recv_and_a_command_is_answered():
    link = connection()
    assert link.now_us == 0
    first = link.recv(0.0)  # at least one physics step
    assert link.now_us == PHYSICS_DT_US
    assert "HEARTBEAT" in {m.get_type() for m in first}
    assert all(m.get_srcSystem() == SYSTEM_ID for m in first)
    link.send(mavlink.MAVLink_command_long_message(SYSTEM_ID, 1, MavCmd.REQUEST_AUTOPILOT_CAPABILITIES, 0,
                                                   1, *[math.nan] * 6))
    replies = link.recv(0.01)
    assert link.now_us == 6 * PHYSICS_DT_US
    (ack,) = [m for m in replies if m.get_type() == "COMMAND_ACK"]
    assert (ack.command, ack.result) == (MavCmd.REQUEST_AUTOPILOT_CAPABILITIES, MavResult.ACCEPTED)
    assert "AUTOPILOT_VERSION" in {m.get_type() for m in replies}
    assert len(link.truth_times_us) == 1  # one true position every 20 ms


def test_the_same_vehicle_sends_the_same_bytes():
    def frames() -> list[bytes]:
        link = connection()
        return [m.get_msgbuf() for m in link.recv(1.0)]
    a, b = frames(), frames()
    assert len(a) > 50 and a == b
