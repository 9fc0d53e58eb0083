"""Two vehicles in one autopilot process (--vehicles 2, instances 170 and 171) over real UDP: each client on its
instance's API port hears its own vehicle only, both vehicles sit in one world frame 3 m apart, and two vehicles
flown into each other both report the crash, each naming the other."""

import math
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.geodesy import LocalProjection
from sim.mavlink import DEG_E7, FlightMode, MavCmd, MavResult
from sim.world.fleet import FLEET_SPACING_M
from tests.autopilot_process import mavlink_client, running_autopilot, send_command

M = mavlink
FIRST = 170
pytestmark = [pytest.mark.sitl, pytest.mark.instances(FIRST, FIRST + 1)]
SPEEDUP = 10  # two vehicles in one process: about half one vehicle's top speed on a busy machine
GCS = 245


class Client:
    """One pymavlink client on one instance's API link: what it heard, by sender, and the vehicle's state."""

    def __init__(self, ap, instance: int) -> None:
        self.system_id = instance + 1
        self.mav = mavlink_client(ap, instance=instance)
        self.senders: set[int] = set()
        self.kinds: set[str] = set()
        self.texts: list[str] = []
        self.mode: FlightMode | None = None
        self.armed = False
        self.time_ms = 0
        self.position: tuple[int, int, int] | None = None  # GLOBAL_POSITION_INT lat, lon (degE7), relative alt mm
        self._next_heartbeat_s = 0.0

    def pump(self) -> None:
        """Everything waiting now, and a GCS heartbeat every 50 ms of wall time."""
        if time.monotonic() >= self._next_heartbeat_s:
            self.mav.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._next_heartbeat_s = time.monotonic() + 0.05
        while (msg := self.mav.recv_match(blocking=False)) is not None:
            self._note(msg)

    def _note(self, msg) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return
        self.senders.add(msg.get_srcSystem())
        self.kinds.add(kind)
        if hasattr(msg, "time_boot_ms"):
            self.time_ms = max(self.time_ms, msg.time_boot_ms)
        if kind == "STATUSTEXT":
            self.texts.append(msg.text)
        elif kind == "HEARTBEAT" and msg.type != M.MAV_TYPE_GCS:
            self.mode = FlightMode.from_custom_mode(msg.custom_mode)
            self.armed = bool(msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
        elif kind == "GLOBAL_POSITION_INT":
            self.position = (msg.lat, msg.lon, msg.relative_alt)

    def command(self, cmd: int, *params: float) -> int:
        ack, others = send_command(self.mav, self.system_id, cmd, *params)
        for msg in others:
            self._note(msg)
        return ack.result


def pump_until(clients: list[Client], done, wall_s: float) -> bool:
    deadline = time.monotonic() + wall_s
    while time.monotonic() < deadline:
        for client in clients:
            client.pump()
        if done():
            return True
        time.sleep(0.002)
    return False


@pytest.fixture(scope="module")
def fleet():
    with running_autopilot(FIRST, None, None, speedup=SPEEDUP, vehicles=2) as ap:
        yield ap, [Client(ap, FIRST), Client(ap, FIRST + 1)]


def test_each_client_hears_its_own_vehicle_only_and_both_share_one_world_frame(fleet):
    _, clients = fleet
    assert pump_until(clients, lambda: all(c.position is not None and c.mode is not None for c in clients), 10.0)
    start_ms = clients[0].time_ms
    assert pump_until(clients, lambda: clients[0].time_ms > start_ms + 2000, 10.0)  # 2 s simulated of streams
    for client in clients:
        assert client.senders == {client.system_id}, client.senders
        assert {"HEARTBEAT", "GLOBAL_POSITION_INT", "ATTITUDE", "SYS_STATUS"} <= client.kinds
    (lat0, lon0, _), (lat1, lon1, _) = (c.position for c in clients)  # type: ignore[misc]
    north_m, east_m, _ = LocalProjection(lat0 / DEG_E7, lon0 / DEG_E7, 0.0).to_local(lat1 / DEG_E7, lon1 / DEG_E7, 0.0)
    assert abs(north_m - FLEET_SPACING_M) < 0.3 and abs(east_m) < 0.3  # instance 171 spawned 3 m north


def test_two_vehicles_flown_into_each_other_both_report_the_crash(fleet):
    _, clients = fleet
    assert pump_until(clients, lambda: all(c.position is not None for c in clients), 10.0)
    for client in clients:
        assert client.command(MavCmd.COMPONENT_ARM_DISARM, 1) == MavResult.ACCEPTED
        assert client.command(MavCmd.NAV_TAKEOFF, math.nan, 0, 0, math.nan, math.nan, math.nan, math.nan) == 0
    armed_ms = clients[0].time_ms
    assert pump_until(clients, lambda: all(c.mode is FlightMode.LOITER and c.armed for c in clients)
                      and clients[0].time_ms > armed_ms + 4000, 20.0)
    assert not any(text.startswith("Crash") for c in clients for text in c.texts)
    # both to the point between them, at the height they hold
    lat = round(sum(c.position[0] for c in clients) / 2)  # type: ignore[index]
    lon = round(sum(c.position[1] for c in clients) / 2)  # type: ignore[index]
    for client in clients:
        assert client.command(MavCmd.DO_REPOSITION, -1, 1, 0, math.nan, lat / DEG_E7, lon / DEG_E7,
                              math.nan) == MavResult.ACCEPTED
    expected = {c.system_id: f"Crash: the vehicle hit the vehicle of instance {other.system_id - 1}"
                for c, other in zip(clients, clients[::-1], strict=True)}
    assert pump_until(clients, lambda: all(expected[c.system_id] in c.texts for c in clients), 20.0), \
        [c.texts for c in clients]
    for client in clients:
        assert client.senders == {client.system_id}
