"""One mission item, as MISSION_ITEM_INT carries it on the wire and as the mission files store it."""

import struct
from dataclasses import astuple, dataclass

_FLOAT32 = struct.Struct("<f")


@dataclass(frozen=True, slots=True)
class MissionItem:
    """The fields of one MISSION_ITEM_INT.

    For the global frames `x` and `y` are latitude and longitude in degrees * 1e7 and `z` is the
    altitude in metres (relative to home for MAV_FRAME_GLOBAL_RELATIVE_ALT_INT). For the local
    frames `x` and `y` are metres * 1e4, as MISSION_ITEM_INT encodes them. `param1..4` mean what
    the command's MAV_CMD definition says.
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
    mission_type: int = 0

    def wire_fields(self) -> tuple:
        """The fields as MISSION_ITEM_INT carries them: floats as float32 bytes, so NaN equals NaN and a
        float64 value equals what comes back after a round trip. Two items are the same on the wire
        exactly when these are equal."""
        return tuple(_FLOAT32.pack(v) if isinstance(v, float) else v for v in astuple(self))
