"""The one mission item type: MISSION_ITEM_INT's fields, with their one wire encoding (both sides use it)."""

import struct
from dataclasses import astuple, dataclass

from .dialect import MAVLinkMessage, mavlink
from .enums import MavFrame, MavMissionResult, MavMissionType

DEG_E7 = 1e7
"""MISSION_ITEM_INT scale of latitude and longitude (degrees * 1e7)."""
LOCAL_E4 = 1e4
"""MISSION_ITEM_INT scale of local x/y (metres * 1e4)."""
GLOBAL_FRAMES = frozenset({MavFrame.GLOBAL, MavFrame.GLOBAL_INT, MavFrame.GLOBAL_RELATIVE_ALT,
                           MavFrame.GLOBAL_RELATIVE_ALT_INT})
_FLOAT32 = struct.Struct("<f")
_CRC_LAYOUT = struct.Struct("<HBHBBffffiif")
_INT32_LIMIT = 2**31


@dataclass(frozen=True, slots=True)
class MissionItem:
    """The fields of one MISSION_ITEM_INT.

    Global frames: `x`/`y` are latitude/longitude in degrees * 1e7, `z` the altitude in metres
    (above home for the relative-altitude frames, AMSL otherwise). MAV_FRAME_LOCAL_NED: `x`/`y`
    are north/east in metres * 1e4 and `z` is down in metres, all from the map origin.
    `param1..4` mean what the command's MAV_CMD definition says.
    """

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = int(MavMissionType.MISSION)

    def wire_fields(self) -> tuple:
        """The fields as MISSION_ITEM_INT carries them: floats as float32 bytes, so NaN equals NaN and a
        float64 value equals what comes back after a round trip. Two items are the same on the wire
        exactly when these are equal."""
        return tuple(_FLOAT32.pack(v) if isinstance(v, float) else v for v in astuple(self))

    def packed(self) -> bytes:
        """The item's fields in MISSION_ITEM_INT wire encoding (float32 bit patterns), for PX4's mission CRC."""
        return _CRC_LAYOUT.pack(self.seq, self.frame, self.command, self.current, self.autocontinue,
                                self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z)

    def to_message(self, target_system: int, target_component: int) -> MAVLinkMessage:
        """MISSION_ITEM_INT to `target_system`/`target_component`."""
        return mavlink.MAVLink_mission_item_int_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current, self.autocontinue,
            self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z, self.mission_type,
        )

    def to_legacy_message(self, target_system: int, target_component: int) -> MAVLinkMessage:
        """The float MISSION_ITEM (degrees, metres) that older clients request."""
        scale = _xy_scale(self.frame) or 1.0
        return mavlink.MAVLink_mission_item_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current, self.autocontinue,
            self.param1, self.param2, self.param3, self.param4, self.x / scale, self.y / scale, self.z,
            self.mission_type,
        )

    @classmethod
    def from_message(cls, msg: MAVLinkMessage) -> "MissionItem":
        """A received MISSION_ITEM_INT."""
        return cls(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue, msg.param1, msg.param2,
                   msg.param3, msg.param4, msg.x, msg.y, msg.z, msg.mission_type)

    @classmethod
    def from_legacy_message(cls, msg: MAVLinkMessage) -> "tuple[MissionItem | None, MavMissionResult]":
        """A float MISSION_ITEM in MISSION_ITEM_INT form; a coordinate that cannot be scaled is INVALID_PARAM5/6."""
        scale = _xy_scale(msg.frame)
        scaled = []
        for value, problem in ((msg.x, MavMissionResult.INVALID_PARAM5_X), (msg.y, MavMissionResult.INVALID_PARAM6_Y)):
            if scale is None:
                scaled.append(0)
                continue
            if not abs(value * scale) < _INT32_LIMIT:  # also catches NaN
                return None, problem
            scaled.append(round(value * scale))
        item = cls(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue, msg.param1, msg.param2,
                   msg.param3, msg.param4, scaled[0], scaled[1], msg.z, msg.mission_type)
        return item, MavMissionResult.ACCEPTED


def _xy_scale(frame: int) -> float | None:
    """MISSION_ITEM_INT's x/y scale in `frame` (None: x and y carry no position)."""
    if frame in GLOBAL_FRAMES:
        return DEG_E7
    return LOCAL_E4 if frame == MavFrame.LOCAL_NED else None
