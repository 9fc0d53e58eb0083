"""Failsafes over real UDP against one autopilot process at 20x: a pre-arm refusal outside an uploaded fence, a
GCS link loss that spoofed heartbeats from another system cannot hold off (it returns, reports RTL until it
disarms, and the link's return is announced once), and a geofence breach that holds before the fence."""

import math
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.param_protocol import int_to_wire
from sim.geodesy import LocalProjection
from sim.mavlink import DEG_E7, FlightMode, MavCmd, MavFrame, MavMissionType
from tests.autopilot_process import mavlink_client, running_autopilot, send_command
from tests.conftest import SHIPPED_MAPS_DIR

M = mavlink
INSTANCE = 100
pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
VEHICLE_HEARTBEAT_PERIOD_S = 1.0
START = (5.0, 5.0, 1.5)
SPOOFER = 77
GCS = 245


class Session:
    """The client on the API link, with its own GCS heartbeat and a log of STATUSTEXT, modes and positions."""

    def __init__(self, ap) -> None:
        self.ap = ap
        self.mav = mavlink_client(ap)
        self.params: dict[str, float] = {}
        self.texts: list[tuple[int, str]] = []
        self.modes: list[tuple[int, FlightMode | None, bool]] = []
        self.north_m = 0.0
        self.time_ms = 0
        self.home = None
        self.armed_at_ms = 0

    def pump(self, wall_s: float, heartbeat_from: int | None = GCS, until=None) -> bool:
        """Read for wall_s, sending a GCS heartbeat every 50 ms of wall time (1 s simulated at 20x) from system
        `heartbeat_from` (None: silence); True as soon as until() holds."""
        deadline = time.monotonic() + wall_s
        next_heartbeat = 0.0
        while time.monotonic() < deadline:
            if heartbeat_from is not None and time.monotonic() >= next_heartbeat:
                own, self.mav.mav.srcSystem = self.mav.mav.srcSystem, heartbeat_from
                self.mav.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                self.mav.mav.srcSystem = own
                next_heartbeat = time.monotonic() + 0.05
            msg = self.mav.recv_match(blocking=True, timeout=0.01)
            if msg is not None:
                self._note(msg)
            if until is not None and until():
                return True
        return until is None

    def _note(self, msg) -> None:
        kind = msg.get_type()
        if hasattr(msg, "time_boot_ms"):
            self.time_ms = max(self.time_ms, msg.time_boot_ms)
        if kind == "STATUSTEXT":
            self.texts.append((self.time_ms, msg.text))
        elif kind == "HEARTBEAT" and msg.get_srcSystem() == self.ap.system_id and msg.type != M.MAV_TYPE_GCS:
            armed = bool(msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
            self.modes.append((self.time_ms, FlightMode.from_custom_mode(msg.custom_mode), armed))
        elif kind == "LOCAL_POSITION_NED" and self.home is not None:
            self.north_m = max(self.north_m, msg.x - self.home.x)
        elif kind == "HOME_POSITION":
            self.home = msg
        elif kind == "PARAM_VALUE":
            self.params[msg.param_id] = msg.param_value

    def command(self, cmd, *params):
        ack, others = send_command(self.mav, self.ap.system_id, cmd, *params)
        for msg in others:
            self._note(msg)
        return ack.result

    def set_param(self, name: str, value: float, integer: bool = True) -> None:
        wire = int_to_wire(int(value)) if integer else value
        kind = M.MAV_PARAM_TYPE_INT32 if integer else M.MAV_PARAM_TYPE_REAL32
        self.params.pop(name, None)
        self.mav.mav.param_set_send(self.ap.system_id, 1, name.encode(), wire, kind)
        assert self.pump(3.0, until=lambda: self.params.get(name) == wire)

    def mode(self) -> FlightMode | None:
        return self.modes[-1][1] if self.modes else None

    def armed(self) -> bool:
        return bool(self.modes) and self.modes[-1][2]

    def has_text(self, start: str) -> bool:
        return any(text.startswith(start) for _, text in self.texts)

    def global_point(self, north_m: float, east_m: float = 0.0) -> tuple[int, int]:
        home = self.home
        lat, lon, _ = LocalProjection(home.latitude * 1e-7, home.longitude * 1e-7, 0.0).to_global(north_m, east_m, 0.0)
        return round(lat * DEG_E7), round(lon * DEG_E7)

    def upload_fence(self, vertices_ne_m) -> list[int]:
        """Upload one inclusion polygon (offsets from home) with the mission protocol; the MISSION_ACK types."""
        fence = MavMissionType.FENCE
        self.mav.mav.mission_count_send(self.ap.system_id, 1, len(vertices_ne_m), fence)
        acks = []
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and not acks:
            msg = self.mav.recv_match(type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True, timeout=0.5)
            if msg is None:
                continue
            if msg.get_type() == "MISSION_ACK":
                acks.append(msg.type)
                break
            x, y = self.global_point(*vertices_ne_m[msg.seq])
            self.mav.mav.mission_item_int_send(self.ap.system_id, 1, msg.seq, MavFrame.GLOBAL,
                                               MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, 0, 1,
                                               float(len(vertices_ne_m)), 0, 0, 0, x, y, 0.0, fence)
        return acks


def take_off(s: Session) -> None:
    s.armed_at_ms = s.time_ms
    assert s.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert s.command(M.MAV_CMD_NAV_TAKEOFF, math.nan, 0, 0, math.nan, math.nan, math.nan, math.nan) == 0
    assert s.pump(10.0, until=lambda: s.mode() is FlightMode.LOITER and s.armed() and s.time_ms > s.armed_at_ms + 3000)


def test_prearm_refusal_link_loss_and_geofence_over_udp():
    with running_autopilot(INSTANCE, OPEN_MAP, START, speedup=20) as ap:
        s = Session(ap)
        assert s.pump(5.0, until=lambda: s.home is not None and bool(s.modes))

        # Pre-arm: a polygon of two vertices is refused at upload; one away from home refuses arming.
        assert s.upload_fence([(20.0, 20.0), (30.0, 20.0)]) == [M.MAV_MISSION_ERROR]
        assert s.upload_fence([(20.0, 20.0), (30.0, 20.0), (30.0, 30.0)]) == [M.MAV_MISSION_ACCEPTED]
        assert s.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_TEMPORARILY_REJECTED
        assert s.pump(1.0, until=lambda: s.has_text("Preflight Fail: Vehicle outside geofence"))
        s.mav.mav.mission_clear_all_send(ap.system_id, 1, MavMissionType.FENCE)

        # Link loss: heartbeats from system 77 do not hold it off; it returns and says RTL until it disarms.
        for name, value in (("NAV_DLL_ACT", 2), ("COM_DL_LOSS_T", 5), ("COM_FAIL_ACT_T", 0)):
            s.set_param(name, value, integer=name == "NAV_DLL_ACT")
        take_off(s)
        silent_from_ms = s.time_ms
        assert s.pump(5.0, heartbeat_from=SPOOFER, until=lambda: s.mode() is FlightMode.RTL)
        # COM_DL_LOSS_T after the last GCS heartbeat (at most one pump before silent_from_ms); the mode is
        # seen on the vehicle's next 1 Hz HEARTBEAT
        assert 4.2 <= (s.time_ms - silent_from_ms) * 1e-3 <= 5.0 + VEHICLE_HEARTBEAT_PERIOD_S + 0.2
        assert s.has_text("Failsafe activated: data link lost (Return)")
        assert s.pump(10.0, until=lambda: not s.armed())
        flown = [mode for t, mode, armed in s.modes if t >= silent_from_ms and armed]
        assert FlightMode.RTL in flown and FlightMode.LAND not in flown
        assert sum(text == "Data link regained" for _, text in s.texts) == 1

        # Geofence: a target beyond GF_MAX_HOR_DIST is denied; set under way, the fence holds the vehicle short.
        s.set_param("NAV_DLL_ACT", 0)
        s.set_param("GF_MAX_HOR_DIST", 8.0, integer=False)
        take_off(s)
        assert reposition(s, 20.0) == M.MAV_RESULT_DENIED
        assert s.has_text("Reposition denied: the target is") or s.pump(1.0, until=lambda: s.has_text(
            "Reposition denied: the target is"))
        s.set_param("GF_MAX_HOR_DIST", 0.0, integer=False)
        assert reposition(s, 20.0) == M.MAV_RESULT_ACCEPTED
        s.pump(0.05)
        s.set_param("GF_MAX_HOR_DIST", 8.0, integer=False)
        s.north_m = 0.0
        assert s.pump(5.0, until=lambda: s.has_text("Failsafe activated: Geofence breached"))
        s.pump(0.5)
        assert 3.0 < s.north_m < 8.0 and s.mode() is FlightMode.LOITER


def reposition(s: Session, north_m: float) -> int:
    """DO_REPOSITION (COMMAND_LONG, degrees) to north_m north of home at the present altitude."""
    x, y = s.global_point(north_m)
    return s.command(M.MAV_CMD_DO_REPOSITION, -1, 1, 0, math.nan, x * 1e-7, y * 1e-7, math.nan)
