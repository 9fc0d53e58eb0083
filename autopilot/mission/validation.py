"""Checks one mission item on arrival and names what is wrong with the specific MAV_MISSION_RESULT."""

import math

from sim.mavlink import FENCE_RALLY_COMMANDS, GLOBAL_FRAMES, MavCmd, MavFrame, MavMissionResult, MissionItem

from .geometry import POSITION_FRAMES, MissionFrames

POSITION_COMMANDS = frozenset({MavCmd.NAV_WAYPOINT, MavCmd.NAV_LOITER_TIME, MavCmd.NAV_LAND, MavCmd.NAV_TAKEOFF})
OTHER_COMMANDS = frozenset({MavCmd.NAV_RETURN_TO_LAUNCH, MavCmd.NAV_DELAY, MavCmd.DO_CHANGE_SPEED})
SUPPORTED_COMMANDS = POSITION_COMMANDS | OTHER_COMMANDS

_OUTSIDE_ON_AXIS = (
    MavMissionResult.INVALID_PARAM5_X, MavMissionResult.INVALID_PARAM6_Y, MavMissionResult.INVALID_PARAM7,
)
"""The result naming the coordinate (north/x, east/y, down/z) that lies outside the map."""
# DO_CHANGE_SPEED param2: -1 keeps the speed, -2 returns to the default (MPC_XY_CRUISE)
SPEED_UNCHANGED = -1.0
SPEED_DEFAULT = -2.0


class ItemValidator:
    """`validator(item) -> MAV_MISSION_RESULT`: MavMissionResult.ACCEPTED or the first problem found.

    Positional commands need a position frame, finite in-range coordinates and a point inside
    the map boundary; the failing coordinate is named as INVALID_PARAM5/6/7 (x/lat, y/lon, z).
    """

    def __init__(self, frames: MissionFrames) -> None:
        self._frames = frames

    def __call__(self, item: MissionItem) -> MavMissionResult:
        if item.command in FENCE_RALLY_COMMANDS:
            return MavMissionResult.ERROR
        if item.command not in SUPPORTED_COMMANDS:
            return MavMissionResult.UNSUPPORTED
        if item.command in POSITION_COMMANDS:
            if item.frame not in POSITION_FRAMES:
                return MavMissionResult.UNSUPPORTED_FRAME
            result = self._check_position(item)
        elif item.frame not in POSITION_FRAMES | {MavFrame.MISSION}:
            return MavMissionResult.UNSUPPORTED_FRAME
        else:
            result = MavMissionResult.ACCEPTED
        return result if result != MavMissionResult.ACCEPTED else _check_params(item)

    def _check_position(self, item: MissionItem) -> MavMissionResult:
        here = item.frame in GLOBAL_FRAMES and item.x == 0 and item.y == 0
        if item.command == MavCmd.NAV_LAND and here:
            return MavMissionResult.ACCEPTED  # land where the vehicle is
        if item.frame in GLOBAL_FRAMES and abs(item.x) > 90 * 10**7:
            return MavMissionResult.INVALID_PARAM5_X
        if item.frame in GLOBAL_FRAMES and abs(item.y) > 180 * 10**7:
            return MavMissionResult.INVALID_PARAM6_Y
        z_matters = item.command != MavCmd.NAV_LAND
        if z_matters and not math.isfinite(item.z):
            return MavMissionResult.INVALID_PARAM7
        bounds = self._frames.bounds
        if bounds is None:
            return MavMissionResult.ACCEPTED
        if here and item.command == MavCmd.NAV_TAKEOFF:  # straight up from where it stands: only the altitude is known
            down_m = self._frames.down_m(item.frame, item.z)
            inside = bounds.min_ned_m[2] <= down_m <= bounds.max_ned_m[2]
            return MavMissionResult.ACCEPTED if inside else MavMissionResult.INVALID_PARAM7
        pos_ned_m = self._frames.position_ned_m(item.frame, item.x, item.y, item.z if z_matters else 0.0)
        axis = bounds.axis_outside(pos_ned_m if z_matters else (pos_ned_m[0], pos_ned_m[1], bounds.min_ned_m[2]))
        return MavMissionResult.ACCEPTED if axis is None else _OUTSIDE_ON_AXIS[axis]


def _check_params(item: MissionItem) -> MavMissionResult:
    """Parameter ranges the executive relies on; NaN means 'unset' and takes the default."""
    p1, p2 = item.param1, item.param2
    if item.command == MavCmd.NAV_WAYPOINT:
        if p1 < 0 or math.isinf(p1):
            return MavMissionResult.INVALID_PARAM1
        if p2 < 0 or math.isinf(p2):
            return MavMissionResult.INVALID_PARAM2
    elif item.command in (MavCmd.NAV_LOITER_TIME, MavCmd.NAV_DELAY):
        unset = item.command == MavCmd.NAV_LOITER_TIME and math.isnan(p1)  # no hold time: flown as 0 s
        if not unset and not (math.isfinite(p1) and p1 >= 0):
            return MavMissionResult.INVALID_PARAM1
    elif item.command == MavCmd.DO_CHANGE_SPEED:
        speed_ok = math.isfinite(p2) and (p2 > 0 or p2 in (SPEED_UNCHANGED, SPEED_DEFAULT))
        if not speed_ok:
            return MavMissionResult.INVALID_PARAM2
    return MavMissionResult.ACCEPTED
