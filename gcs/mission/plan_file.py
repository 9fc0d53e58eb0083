"""QGroundControl .plan files (JSON, fileType "Plan", mission version 2), read and write.

PX4 convention: no home item; the planned home goes in `plannedHomePosition` and mission item 0 is
the first real item. The file stores the float frames (3 = GLOBAL_RELATIVE_ALT) with lat/lon in degrees,
as QGC writes them; MissionItems carry the MISSION_ITEM_INT frames (6) with lat/lon in degrees * 1e7.
Reading then writing gives the same items. MAVSDK's importer needs geoFence and rallyPoints version 2.
"""

import json
import math
import pathlib
from dataclasses import dataclass

from sim import vec3
from sim.errors import UserError
from sim.mavlink import MavFrame, MissionItem

_INT_TO_FILE: dict[int, int] = {
    MavFrame.GLOBAL_INT: MavFrame.GLOBAL,
    MavFrame.GLOBAL_RELATIVE_ALT_INT: MavFrame.GLOBAL_RELATIVE_ALT,
    MavFrame.GLOBAL_TERRAIN_ALT_INT: MavFrame.GLOBAL_TERRAIN_ALT,
}
_FILE_TO_INT: dict[int, int] = {file_frame: int_frame for int_frame, file_frame in _INT_TO_FILE.items()}
GLOBAL_FRAMES = frozenset(_INT_TO_FILE) | frozenset(_FILE_TO_INT)
LOCAL_FRAMES = frozenset({MavFrame.LOCAL_NED, MavFrame.LOCAL_ENU, MavFrame.LOCAL_OFFSET_NED})


def file_frame(frame: int) -> int:
    """The frame a file writes for a MISSION_ITEM_INT frame (6 -> 3); others unchanged."""
    return _INT_TO_FILE.get(frame, frame)


def wire_frame(frame: int) -> int:
    """The MISSION_ITEM_INT frame for a frame read from a file (3 -> 6); others unchanged."""
    return _FILE_TO_INT.get(frame, frame)


def position_scale(frame: int) -> float:
    """What MISSION_ITEM_INT's x and y are multiplied by: 1e7 for degrees, 1e4 for local metres, 1 otherwise."""
    if frame in GLOBAL_FRAMES:
        return 1e7
    if frame in LOCAL_FRAMES:
        return 1e4
    return 1.0

_PX4 = 12
_QUADROTOR = 2
_ALTITUDE_MODE_RELATIVE = 1
_GROUND_STATION = "treehop"


@dataclass(frozen=True, slots=True)
class MissionFile:
    """A mission read from a file: its items (seq from 0) and the planned home (lat deg, lon deg, alt m AMSL)."""

    items: list[MissionItem]
    planned_home: tuple[float, float, float]


def plan_document(items: list[MissionItem], planned_home: tuple[float, float, float], cruise_speed_mps: float) -> dict:
    """The .plan JSON object for `items`."""
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": _GROUND_STATION,
        "mission": {
            "version": 2,
            "firmwareType": _PX4,
            "vehicleType": _QUADROTOR,
            "cruiseSpeed": cruise_speed_mps,
            "hoverSpeed": cruise_speed_mps,
            "globalPlanAltitudeMode": _ALTITUDE_MODE_RELATIVE,
            "plannedHomePosition": list(planned_home),
            "items": [_simple_item(item) for item in items],
        },
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
    }


def write_plan(
    path: pathlib.Path, items: list[MissionItem], planned_home: tuple[float, float, float], cruise_speed_mps: float
) -> None:
    text = json.dumps(plan_document(items, planned_home, cruise_speed_mps), indent=2, allow_nan=False)
    pathlib.Path(path).write_text(text + "\n")


def read_plan(path: pathlib.Path) -> MissionFile:
    """The mission of a .plan file; UserError naming the file and the item for anything malformed."""
    path = pathlib.Path(path)
    try:
        document = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise UserError(
            f"{path}: not a readable .plan JSON file ({error}): export it again from QGroundControl"
        ) from None
    if (
        not isinstance(document, dict)
        or document.get("fileType") != "Plan"
        or not isinstance(document.get("mission"), dict)
    ):
        raise UserError(f'{path}: not a QGroundControl plan (needs "fileType": "Plan" and a "mission" object)')
    mission = document["mission"]
    raw_items = mission.get("items")
    if not isinstance(raw_items, list) or not raw_items:
        raise UserError(f"{path}: the mission has no items")
    home = mission.get("plannedHomePosition", [math.nan] * 3)
    if not (isinstance(home, list) and len(home) == 3):
        raise UserError(f"{path}: plannedHomePosition must be [lat, lon, alt]")
    items = [_parse_item(path, seq, raw) for seq, raw in enumerate(raw_items)]
    return MissionFile(items, vec3.as_vec3(_number(path, "plannedHomePosition", v) for v in home))


def _simple_item(item: MissionItem) -> dict:
    scale = position_scale(item.frame)
    params = [item.param1, item.param2, item.param3, item.param4, item.x / scale, item.y / scale, item.z]
    entry = {
        "type": "SimpleItem",
        "command": item.command,
        "frame": file_frame(item.frame),
        "doJumpId": item.seq + 1,
        "autoContinue": bool(item.autocontinue),
        "params": [None if math.isnan(value) else value for value in params],
    }
    if item.frame in GLOBAL_FRAMES:
        entry |= {"AltitudeMode": _ALTITUDE_MODE_RELATIVE, "Altitude": item.z, "AMSLAltAboveTerrain": None}
    return entry


def _parse_item(path: pathlib.Path, seq: int, raw: object) -> MissionItem:
    where = f"{path}: mission item {seq + 1}"
    if not isinstance(raw, dict) or raw.get("type") != "SimpleItem":
        got = raw.get("type") if isinstance(raw, dict) else raw
        raise UserError(f"{where}: only SimpleItem entries are supported (got {got!r})")
    missing = [key for key in ("command", "frame", "params", "autoContinue") if key not in raw]
    if missing:
        raise UserError(f"{where}: missing {', '.join(missing)}")
    params = raw["params"]
    if not isinstance(params, list) or len(params) != 7:
        raise UserError(f"{where}: params must be a list of 7 numbers (param1-4, lat, lon, alt)")
    values = [_number(path, f"mission item {seq + 1} params", v) for v in params]
    frame = wire_frame(_integer(where, "frame", raw["frame"]))
    scale = position_scale(frame)
    return MissionItem(
        seq=seq,
        frame=frame,
        command=_integer(where, "command", raw["command"]),
        current=int(seq == 0),
        autocontinue=int(bool(raw["autoContinue"])),
        param1=values[0],
        param2=values[1],
        param3=values[2],
        param4=values[3],
        x=_scaled(values[4], scale),
        y=_scaled(values[5], scale),
        z=values[6],
    )


def _number(path: pathlib.Path, what: str, value: object) -> float:
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UserError(f"{path}: {what}: {value!r} is not a number")
    return math.nan if math.isnan(value) else float(value)


def _integer(where: str, what: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise UserError(f"{where}: {what} {value!r} is not an integer")
    return value


def _scaled(value: float, scale: float) -> int:
    return 0 if math.isnan(value) else round(value * scale)
