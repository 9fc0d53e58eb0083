"""Checks one mission item on arrival and names what is wrong with the specific MAV_MISSION_RESULT."""

import math

from .geometry import FRAME_MISSION, GLOBAL_FRAMES, POSITION_FRAMES, MissionFrames
from .store import StoredItem

# MAV_MISSION_RESULT
ACCEPTED = 0
ERROR = 1
UNSUPPORTED_FRAME = 2
UNSUPPORTED = 3
NO_SPACE = 4
INVALID_PARAM1 = 6
INVALID_PARAM2 = 7
INVALID_PARAM5_X = 10
INVALID_PARAM6_Y = 11
INVALID_PARAM7_Z = 12
INVALID_SEQUENCE = 13
DENIED = 14
OPERATION_CANCELLED = 15

# MAV_CMD values the executive flies
NAV_WAYPOINT = 16
NAV_LOITER_TIME = 19
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
NAV_DELAY = 93
DO_CHANGE_SPEED = 178

POSITION_COMMANDS = frozenset({NAV_WAYPOINT, NAV_LOITER_TIME, NAV_LAND, NAV_TAKEOFF})
OTHER_COMMANDS = frozenset({NAV_RETURN_TO_LAUNCH, NAV_DELAY, DO_CHANGE_SPEED})
SUPPORTED_COMMANDS = POSITION_COMMANDS | OTHER_COMMANDS
FENCE_RALLY_COMMANDS = frozenset({5000, 5001, 5002, 5003, 5004, 5100})
"""NAV_FENCE_* and NAV_RALLY_POINT: PX4 answers ERROR when they appear in a plain mission."""

# DO_CHANGE_SPEED param2: -1 keeps the speed, -2 returns to the default (MPC_XY_CRUISE)
SPEED_UNCHANGED = -1.0
SPEED_DEFAULT = -2.0


class ItemValidator:
    """`validator(item) -> MAV_MISSION_RESULT`: ACCEPTED or the first problem found.

    Positional commands need a position frame, finite in-range coordinates and a point inside
    the map boundary; the failing coordinate is named as INVALID_PARAM5/6/7 (x/lat, y/lon, z).
    """

    def __init__(self, frames: MissionFrames) -> None:
        self._frames = frames

    def __call__(self, item: StoredItem) -> int:
        if item.command in FENCE_RALLY_COMMANDS:
            return ERROR
        if item.command not in SUPPORTED_COMMANDS:
            return UNSUPPORTED
        if item.command in POSITION_COMMANDS:
            if item.frame not in POSITION_FRAMES:
                return UNSUPPORTED_FRAME
            result = self._check_position(item)
        elif item.frame not in POSITION_FRAMES | {FRAME_MISSION}:
            return UNSUPPORTED_FRAME
        else:
            result = ACCEPTED
        return result if result != ACCEPTED else _check_params(item)

    def _check_position(self, item: StoredItem) -> int:
        here = item.frame in GLOBAL_FRAMES and item.x == 0 and item.y == 0
        if item.command == NAV_LAND and here:
            return ACCEPTED  # land where the vehicle is
        if item.frame in GLOBAL_FRAMES and abs(item.x) > 90 * 10**7:
            return INVALID_PARAM5_X
        if item.frame in GLOBAL_FRAMES and abs(item.y) > 180 * 10**7:
            return INVALID_PARAM6_Y
        z_matters = item.command != NAV_LAND
        if z_matters and not math.isfinite(item.z):
            return INVALID_PARAM7_Z
        bounds = self._frames.bounds
        if bounds is None:
            return ACCEPTED
        if here and item.command == NAV_TAKEOFF:  # straight up from where the vehicle stands: only the altitude is known
            down_m = self._frames.down_m(item.frame, item.z)
            inside = bounds.min_ned_m[2] <= down_m <= bounds.max_ned_m[2]
            return ACCEPTED if inside else INVALID_PARAM7_Z
        pos_ned_m = self._frames.position_ned_m(item.frame, item.x, item.y, item.z if z_matters else 0.0)
        axis = bounds.axis_outside(pos_ned_m if z_matters else (pos_ned_m[0], pos_ned_m[1], bounds.min_ned_m[2]))
        return ACCEPTED if axis is None else INVALID_PARAM5_X + axis  # 10, 11, 12 name north, east, down


def _check_params(item: StoredItem) -> int:
    """Parameter ranges the executive relies on; NaN means 'unset' and takes the default."""
    p1, p2 = item.param1, item.param2
    if item.command == NAV_WAYPOINT:
        if p1 < 0 or math.isinf(p1):
            return INVALID_PARAM1
        if p2 < 0 or math.isinf(p2):
            return INVALID_PARAM2
    elif item.command in (NAV_LOITER_TIME, NAV_DELAY):
        if not (math.isfinite(p1) and p1 >= 0):
            return INVALID_PARAM1
    elif item.command == DO_CHANGE_SPEED:
        speed_ok = math.isfinite(p2) and (p2 > 0 or p2 in (SPEED_UNCHANGED, SPEED_DEFAULT))
        if not speed_ok:
            return INVALID_PARAM2
    return ACCEPTED
