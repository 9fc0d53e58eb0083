"""What the ground station knows of the vehicle, built only from the telemetry it receives (pure)."""

from dataclasses import dataclass, field

from sim.frames import ned_to_enu
from sim.mavlink import FlightMode, MavComponent, MavLandedState, MavModeFlag, MavSeverity, MavSysStatusSensor, mavlink
from sim.vec3 import Vec3

_CRASH_WORDS = ("crash", "collision", "collided")
_FAILSAFE_PREFIX = "Failsafe activated"
_CHUNK_LENGTH = 50
"""STATUSTEXT's text field: a chunked text (id != 0) ends with a chunk shorter than this."""


@dataclass(frozen=True, slots=True)
class VehicleEvent:
    """One STATUSTEXT (its chunks joined), on the autopilot's clock."""

    time_us: int
    severity: int
    text: str


@dataclass(frozen=True, slots=True)
class PositionSample:
    """One LOCAL_POSITION_NED, turned into the map's ENU frame, on the autopilot's clock."""

    time_us: int
    pos_enu_m: Vec3
    vel_enu_mps: Vec3


@dataclass(frozen=True, slots=True)
class HomePosition:
    """HOME_POSITION: where the vehicle spawned, geodetic and in the local frame (NED, metres)."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    pos_ned_m: Vec3


@dataclass(slots=True)
class VehicleView:
    """The vehicle's state as telemetry reports it. `update(msg)` takes every message the link receives.

    Only system `wanted_system_id` is the vehicle (PX4 SITL: instance + 1); `system_id` is set once its
    autopilot's heartbeat is heard. Other systems' messages are ignored, and the autopilots among them
    are remembered in `other_autopilots` so a missing vehicle can be told apart from a wrong one.
    """

    wanted_system_id: int = 1
    system_id: int | None = None
    other_autopilots: set[int] = field(default_factory=set)
    armed: bool = False
    custom_mode: int = 0
    system_status: int = 0
    landed_state: int = MavLandedState.UNDEFINED
    sensors_healthy: bool = False
    """Every enabled sensor of SYS_STATUS healthy, the pre-arm checks aside (a stored mission the flight replaces
    can fail them)."""
    armable: bool = False
    """SYS_STATUS's pre-arm check bit healthy (or not enabled): what QGC shows as "Ready To Fly"."""
    time_us: int = 0
    home: HomePosition | None = None
    position: PositionSample | None = None
    mission_seq: int = 0
    mission_seq_since_us: int = 0
    """The vehicle time mission_seq took its value at: the newest telemetry time before the first message that
    showed the change, that MISSION_CURRENT or the MISSION_ITEM_REACHED of the item before (the vehicle sends both
    at once; on a lossy link either may be the one that arrives, the other up to a second later). A ground station
    that reads a backlog (its relay or itself held up) learns of the change later than that."""
    mission_total: int = 0
    mission_state: int = 0
    reached_items: set[int] = field(default_factory=set)
    _next_item_since: tuple[int, int] | None = None
    """(the item after the latest newly reached one, the telemetry time before that MISSION_ITEM_REACHED)."""
    crash_reports: list[str] = field(default_factory=list)
    status_texts: list[str] = field(default_factory=list)
    events: list[VehicleEvent] = field(default_factory=list)
    failsafe_reports: list[str] = field(default_factory=list)
    _chunks: dict[int, str] = field(default_factory=dict)
    heartbeats: int = 0

    @property
    def mode(self) -> FlightMode | None:
        """The PX4 flight mode the heartbeat's custom mode names, or None for one treehop does not know."""
        return FlightMode.from_custom_mode(self.custom_mode)

    def update(self, msg: mavlink.MAVLink_message) -> None:
        source = msg.get_srcSystem()
        if source != self.wanted_system_id:
            if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == MavComponent.AUTOPILOT1:
                self.other_autopilots.add(source)
            return
        if self.system_id is None:
            if msg.get_type() != "HEARTBEAT" or msg.get_srcComponent() != MavComponent.AUTOPILOT1:
                return
            self.system_id = source
        handler = _HANDLERS.get(msg.get_type())
        if handler is not None:
            handler(self, msg)
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is not None:
            self.time_us = max(self.time_us, int(boot_ms) * 1000)

    def _heartbeat(self, msg: mavlink.MAVLink_message) -> None:
        if msg.get_srcComponent() != MavComponent.AUTOPILOT1:
            return
        self.heartbeats += 1
        self.armed = bool(msg.base_mode & MavModeFlag.SAFETY_ARMED)
        self.custom_mode = msg.custom_mode
        self.system_status = msg.system_status

    def _sys_status(self, msg: mavlink.MAVLink_message) -> None:
        enabled, health = msg.onboard_control_sensors_enabled, msg.onboard_control_sensors_health
        sensors = enabled & ~MavSysStatusSensor.PREARM_CHECK
        self.sensors_healthy = (health & sensors) == sensors and sensors != 0
        self.armable = not enabled & ~health & MavSysStatusSensor.PREARM_CHECK

    def _extended_sys_state(self, msg: mavlink.MAVLink_message) -> None:
        self.landed_state = msg.landed_state

    def _home_position(self, msg: mavlink.MAVLink_message) -> None:
        self.home = HomePosition(msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3, (msg.x, msg.y, msg.z))

    def _local_position(self, msg: mavlink.MAVLink_message) -> None:
        time_us = int(msg.time_boot_ms) * 1000
        self.position = PositionSample(time_us, ned_to_enu((msg.x, msg.y, msg.z)), ned_to_enu((msg.vx, msg.vy, msg.vz)))

    def _mission_current(self, msg: mavlink.MAVLink_message) -> None:
        if msg.seq != self.mission_seq:
            reached = self._next_item_since
            self.mission_seq_since_us = reached[1] if reached is not None and reached[0] == msg.seq else self.time_us
        self.mission_seq = msg.seq
        self.mission_total = msg.total
        self.mission_state = msg.mission_state

    def _mission_item_reached(self, msg: mavlink.MAVLink_message) -> None:
        if msg.seq not in self.reached_items and msg.seq + 1 != self.mission_seq:
            self._next_item_since = (msg.seq + 1, self.time_us)
        self.reached_items.add(msg.seq)

    def _statustext(self, msg: mavlink.MAVLink_message) -> None:
        text = msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace")
        text = text.rstrip("\x00")
        chunk_id = getattr(msg, "id", 0)
        if chunk_id:
            text = self._chunks.pop(chunk_id, "") + text
            if len(text) % _CHUNK_LENGTH == 0 and len(text) > 0:
                self._chunks[chunk_id] = text  # more to come
                return
        self.status_texts.append(text)
        self.events.append(VehicleEvent(self.time_us, msg.severity, text))
        if msg.severity <= MavSeverity.CRITICAL and any(word in text.lower() for word in _CRASH_WORDS):
            self.crash_reports.append(text)
        if msg.severity <= MavSeverity.CRITICAL and text.startswith(_FAILSAFE_PREFIX):
            self.failsafe_reports.append(text)


_HANDLERS = {
    "HEARTBEAT": VehicleView._heartbeat,
    "SYS_STATUS": VehicleView._sys_status,
    "EXTENDED_SYS_STATE": VehicleView._extended_sys_state,
    "HOME_POSITION": VehicleView._home_position,
    "LOCAL_POSITION_NED": VehicleView._local_position,
    "MISSION_CURRENT": VehicleView._mission_current,
    "MISSION_ITEM_REACHED": VehicleView._mission_item_reached,
    "STATUSTEXT": VehicleView._statustext,
}
