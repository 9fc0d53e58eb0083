"""QGC WPL 110 waypoint text files (MAVProxy, Mission Planner, QGroundControl), read and write.

Twelve tab-separated fields a line after the `QGC WPL 110` header:
INDEX CURRENT FRAME COMMAND PARAM1 PARAM2 PARAM3 PARAM4 LAT/X LON/Y ALT/Z AUTOCONTINUE.
PX4 convention, as in our .plan files: line 0 is the first mission item (no home line), so MAVProxy's
`wp load` uploads exactly the mission. Frames are written as the float frames; reading gives the _INT
frames and degrees * 1e7, and lat/lon are written with 7 decimals so they read back exactly.
"""

import math
import pathlib

from gcs.mission.plan_file import file_frame, position_scale, wire_frame
from sim.errors import UserError
from sim.mavlink import MissionItem

HEADER = "QGC WPL 110"
_FIELDS = 12


def wpl_text(items: list[MissionItem]) -> str:
    lines = [HEADER]
    for item in items:
        scale = position_scale(item.frame)
        x = f"{item.x / scale:.7f}" if scale != 1.0 else str(item.x)
        y = f"{item.y / scale:.7f}" if scale != 1.0 else str(item.y)
        params = "\t".join(repr(float(p)) for p in (item.param1, item.param2, item.param3, item.param4))
        lines.append(
            f"{item.seq}\t{item.current}\t{file_frame(item.frame)}\t{item.command}\t{params}\t{x}\t{y}\t{float(item.z)!r}\t{item.autocontinue}"
        )
    return "\n".join(lines) + "\n"


def write_wpl(path: pathlib.Path, items: list[MissionItem]) -> None:
    pathlib.Path(path).write_text(wpl_text(items))


def read_wpl(path: pathlib.Path) -> list[MissionItem]:
    """The items of a QGC WPL 110 file (any frame, either `current`); UserError with file:line on bad lines."""
    path = pathlib.Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise UserError(f"{path}: cannot read the waypoint file ({error})") from None
    if not lines or lines[0].strip() != HEADER:
        raise UserError(f"{path}:1: the first line must be '{HEADER}'")
    items: list[MissionItem] = []
    for number, line in enumerate(lines[1:], start=2):
        if line.strip() and not line.lstrip().startswith("#"):
            items.append(_parse_line(f"{path}:{number}", line, len(items)))
    if not items:
        raise UserError(f"{path}: the file holds no waypoints")
    return items


def _parse_line(where: str, line: str, seq: int) -> MissionItem:
    fields = line.split()
    if len(fields) != _FIELDS:
        raise UserError(f"{where}: expected {_FIELDS} tab-separated fields, found {len(fields)}")
    try:
        index, current, frame, command, autocontinue = (int(fields[i]) for i in (0, 1, 2, 3, 11))
        values = [_float(text) for text in fields[4:11]]
    except ValueError:
        raise UserError(
            f"{where}: fields must be numbers (index, current, frame, command and autocontinue integers)"
        ) from None
    if index != seq:
        raise UserError(f"{where}: index {index} out of order, expected {seq}")
    frame = wire_frame(frame)
    scale = position_scale(frame)
    return MissionItem(
        seq=seq,
        frame=frame,
        command=command,
        current=current,
        autocontinue=autocontinue,
        param1=values[0],
        param2=values[1],
        param3=values[2],
        param4=values[3],
        x=0 if math.isnan(values[4]) else round(values[4] * scale),
        y=0 if math.isnan(values[5]) else round(values[5] * scale),
        z=values[6],
    )


def _float(text: str) -> float:
    value = float(text)
    return math.nan if math.isnan(value) else value
