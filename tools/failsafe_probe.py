"""A ground station for the failsafe scenarios, timed on the vehicle's simulated clock (time_boot_ms).

    probe = Probe(ap)                       # on the API link of a running autopilot (tests/autopilot_process.py)
    probe.wait(10.0, lambda: probe.mode() is FlightMode.LOITER, "holding")   # AssertionError when not in time
    probe.heartbeat_from = None             # silence: no GCS heartbeat (SPOOFER: another system's)
    probe.setpoint = lambda mav: ...        # streamed every SETPOINT_PERIOD_S of simulated time

Every wait also bounds its wall time (the simulated time over the speed-up, times WALL_FACTOR, plus
WALL_SLACK_S), so a stalled vehicle fails the scenario instead of hanging it.
"""

import math
import time
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from autopilot.param_protocol import int_to_wire
from sim.geodesy import LocalProjection
from sim.mavlink import FlightMode
from tests.autopilot_process import AutopilotProcess, mavlink_client

M = mavlink
GCS, SPOOFER = 245, 77
HEARTBEAT_PERIOD_S = 0.2
SETPOINT_PERIOD_S = 0.1
WALL_FACTOR, WALL_SLACK_S = 3.0, 5.0
COMMAND_WALL_S = 3.0
STATUSTEXT_CHUNK = 50


class Probe:
    def __init__(self, ap: AutopilotProcess) -> None:
        self.ap, self.mav, self.sysid = ap, mavlink_client(ap), ap.system_id
        self.speedup = ap.speedup
        self.time_ms = 0
        self.texts: list[tuple[int, str]] = []
        self.modes: list[tuple[int, FlightMode | None, bool]] = []
        self.pos_ned_m: tuple[float, float, float] | None = None
        self.home_ned_m: tuple[float, float, float] | None = None
        self.home_deg: tuple[float, float] | None = None
        self.reached: list[tuple[int, int]] = []
        """(time_ms, seq) of each MISSION_ITEM_REACHED."""
        self.charge_state: int | None = None
        self.params: dict[str, float] = {}
        self.heartbeat_from: int | None = GCS
        self.last_gcs_heartbeat_ms = 0
        self.setpoint: Callable[[mavlink.MAVLink], None] | None = None
        self.last_setpoint_ms = 0
        self._next_heartbeat_s = self._next_setpoint_s = 0.0
        self._acks: list = []
        self._chunks: dict[int, str] = {}

    # ----- reading --------------------------------------------------------------------------

    def wait(self, sim_s: float, until: Callable[[], bool] | None = None, what: str = "") -> None:
        """Read for sim_s of simulated time, or until until() holds (AssertionError when it does not)."""
        end_ms = self.time_ms + sim_s * 1000.0
        wall_end = time.monotonic() + sim_s / self.speedup * WALL_FACTOR + WALL_SLACK_S
        while time.monotonic() < wall_end:
            if until is not None and until():
                return
            if until is None and self.time_ms >= end_ms:
                return
            if until is not None and self.time_ms > end_ms:
                break
            self._step()
        if until is not None or self.time_ms < end_ms:
            raise AssertionError(f"{what or 'wait'}: not within {sim_s:g} s simulated (at {self.time_ms / 1e3:.1f} s)")

    def _step(self) -> None:
        now = time.monotonic()
        if self.heartbeat_from is not None and now >= self._next_heartbeat_s:
            own, self.mav.mav.srcSystem = self.mav.mav.srcSystem, self.heartbeat_from
            self.mav.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self.mav.mav.srcSystem = own
            if self.heartbeat_from == GCS:
                self.last_gcs_heartbeat_ms = self.time_ms
            self._next_heartbeat_s = now + HEARTBEAT_PERIOD_S / self.speedup
        if self.setpoint is not None and now >= self._next_setpoint_s:
            self.setpoint(self.mav.mav)
            self.last_setpoint_ms = self.time_ms
            self._next_setpoint_s = now + SETPOINT_PERIOD_S / self.speedup
        msg = self.mav.recv_match(blocking=True, timeout=0.005)
        if msg is not None and msg.get_srcSystem() == self.sysid:
            self._note(msg)

    def _note(self, msg) -> None:
        kind = msg.get_type()
        self.time_ms = max(self.time_ms, getattr(msg, "time_boot_ms", 0))
        if kind == "STATUSTEXT":
            self._statustext(msg)
        elif kind == "HEARTBEAT" and msg.type != M.MAV_TYPE_GCS:
            armed = bool(msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
            self.modes.append((self.time_ms, FlightMode.from_custom_mode(msg.custom_mode), armed))
        elif kind == "LOCAL_POSITION_NED":
            self.pos_ned_m = (msg.x, msg.y, msg.z)
        elif kind == "HOME_POSITION":
            self.home_ned_m = (msg.x, msg.y, msg.z)
            self.home_deg = (msg.latitude * 1e-7, msg.longitude * 1e-7)
        elif kind == "MISSION_ITEM_REACHED":
            self.reached.append((self.time_ms, msg.seq))
        elif kind == "BATTERY_STATUS":
            self.charge_state = msg.charge_state
        elif kind == "PARAM_VALUE":
            self.params[msg.param_id] = msg.param_value
        elif kind == "COMMAND_ACK":
            self._acks.append(msg)

    def _statustext(self, msg) -> None:
        """A text longer than one STATUSTEXT comes in chunks sharing an id; the last is shorter than a chunk."""
        if not msg.id:
            self.texts.append((self.time_ms, msg.text))
            return
        self._chunks[msg.id] = self._chunks.get(msg.id, "") + msg.text
        if len(msg.text) < STATUSTEXT_CHUNK:
            self.texts.append((self.time_ms, self._chunks.pop(msg.id)))

    # ----- what was seen --------------------------------------------------------------------

    def mode(self) -> FlightMode | None:
        return self.modes[-1][1] if self.modes else None

    def armed(self) -> bool:
        return bool(self.modes) and self.modes[-1][2]

    def said(self, prefix: str, since_ms: int = 0) -> int | None:
        """When (time_ms) the vehicle first said a STATUSTEXT starting with prefix, at or after since_ms."""
        return next((t for t, text in self.texts if t >= since_ms and text.startswith(prefix)), None)

    def wait_said(self, sim_s: float, prefix: str, since_ms: int = 0) -> int:
        """Wait for a STATUSTEXT starting with prefix (at or after since_ms); when it was said."""
        self.wait(sim_s, lambda: self.said(prefix, since_ms) is not None, repr(prefix))
        return self.said(prefix, since_ms) or 0

    def wait_mode(self, sim_s: float, mode: FlightMode) -> None:
        """Wait for the vehicle's HEARTBEAT to report mode, or the vehicle to disarm."""
        self.wait(sim_s, lambda: self.mode() is mode or not self.armed(), mode.name)

    def count(self, prefix: str, since_ms: int = 0) -> int:
        return sum(t >= since_ms and text.startswith(prefix) for t, text in self.texts)

    def global_point(self, north_m: float, east_m: float) -> tuple[float, float]:
        """(lat, lon) degrees of a point north and east of home."""
        if self.home_deg is None:
            raise AssertionError("no home yet")
        lat, lon, _ = LocalProjection(*self.home_deg, 0.0).to_global(north_m, east_m, 0.0)
        return lat, lon

    def upload(self, mission_type: int, items: list[tuple[int, int, float, float, float, float, float]]) -> int:
        """Upload (command, frame, param1, north_m, east_m, z, param2) items; the MISSION_ACK's result."""
        self.mav.mav.mission_count_send(self.sysid, 1, len(items), mission_type)
        end = time.monotonic() + 10.0
        while time.monotonic() < end:
            msg = self.mav.recv_match(type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True, timeout=0.1)
            if msg is None or msg.get_srcSystem() != self.sysid:
                continue
            if msg.get_type() == "MISSION_ACK":
                return msg.type
            command, frame, param1, north_m, east_m, z, param2 = items[msg.seq]
            lat, lon = self.global_point(north_m, east_m)
            self.mav.mav.mission_item_int_send(self.sysid, 1, msg.seq, frame, command, 0, 1, param1, param2, 0.0,
                                               math.nan, round(lat * 1e7), round(lon * 1e7), z, mission_type)
        raise AssertionError("no MISSION_ACK within 10 s")

    def from_home_m(self) -> tuple[float, float, float]:
        """(north, east, height) of the vehicle from home."""
        if self.pos_ned_m is None or self.home_ned_m is None:
            raise AssertionError("no position or home yet")
        (n, e, d), (hn, he, hd) = self.pos_ned_m, self.home_ned_m
        return n - hn, e - he, hd - d

    # ----- requests -------------------------------------------------------------------------

    def command(self, command: int, *params: float) -> int | None:
        """COMMAND_LONG; its ACK's result (None: none within COMMAND_WALL_S of wall time)."""
        self._acks = []
        p = list(params) + [math.nan] * (7 - len(params))
        self.mav.mav.command_long_send(self.sysid, 1, command, 0, *p)
        end = time.monotonic() + COMMAND_WALL_S
        while time.monotonic() < end:
            self._step()
            ack = next((a for a in self._acks if a.command == command), None)
            if ack is not None:
                return ack.result
        return None

    def set_mode(self, mode: FlightMode) -> int | None:
        main, sub = mode.value
        return self.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, main, sub)

    def set_param(self, name: str, value: float, integer: bool = True) -> None:
        wire = int_to_wire(int(value)) if integer else float(value)
        kind = M.MAV_PARAM_TYPE_INT32 if integer else M.MAV_PARAM_TYPE_REAL32
        self.params.pop(name, None)
        self.mav.mav.param_set_send(self.sysid, 1, name.encode(), wire, kind)
        self.wait(5.0, lambda: name in self.params, f"{name} echoed")

    def ready(self) -> None:
        self.wait(30.0, lambda: self.home_ned_m is not None and self.pos_ned_m is not None and bool(self.modes),
                  "home, position and heartbeat")

    def take_off(self, height_m: float = 2.5) -> None:
        """Arm and climb to height_m above home, then hold (LOITER)."""
        self.set_param("MIS_TAKEOFF_ALT", height_m, integer=False)
        self.wait(30.0, lambda: self.prearm_ok(), "ready to arm")
        assert self.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED, "arming refused"
        assert self.command(M.MAV_CMD_NAV_TAKEOFF) == M.MAV_RESULT_ACCEPTED, "takeoff refused"
        self.wait(height_m * 3 + 10.0, lambda: self.mode() is FlightMode.LOITER and self.from_home_m()[2] >
                  height_m - 0.3, "holding after the takeoff")

    def land_and_disarm(self) -> None:
        if self.armed():
            assert self.set_mode(FlightMode.LAND) == M.MAV_RESULT_ACCEPTED, "land refused"
        self.wait(60.0, lambda: not self.armed(), "disarmed after the landing")

    def prearm_ok(self) -> bool:
        """SYS_STATUS's PREARM_CHECK health bit: arming would be accepted."""
        status = self.mav.messages.get("SYS_STATUS")
        return status is not None and bool(status.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK)
