"""Trajectory -> mission (DESIGN.md "The mission"): takeoff, speed-tagged waypoints along the trajectory, land.

Waypoints are trajectory samples about `spacing_s` of flight apart, with more inserted wherever the
straight leg between two of them is not free in the inflated world, so the mission's polyline stays
inside the collision-free corridor. Each NAV_WAYPOINT is preceded by a DO_CHANGE_SPEED whose param2 is
the planned mean ground speed of the leg that ends at it (never zero, so a leg is never stalled).
Altitudes are relative to HOME, where the vehicle spawned.
"""

import itertools
import math
from dataclasses import dataclass

import numpy as np

from gcs.trajectory.types import Trajectory
from sim import vec3
from sim.errors import UserError
from sim.frames import enu_to_ned
from sim.geodesy import LocalProjection
from sim.mavlink import MavCmd, MavFrame, MissionItem
from sim.world import World

DEFAULT_WAYPOINT_SPACING_S = 0.75
DEFAULT_ACCEPTANCE_RADIUS_M = 0.25
_SPEED_TYPE_GROUND = 1.0
_THROTTLE_UNCHANGED = -1.0


@dataclass(frozen=True, slots=True)
class MissionGeometry:
    """Where the mission is anchored: the map origin's geodetic point and HOME (ENU m) the vehicle spawns at."""

    origin: LocalProjection
    home_enu_m: np.ndarray
    land_enu_m: np.ndarray  # the touchdown point below the goal

    def global_int(self, point_enu_m: np.ndarray) -> tuple[int, int, float]:
        """(lat * 1e7, lon * 1e7, altitude m relative to HOME) of an ENU point."""
        lat_deg, lon_deg, _ = self.origin.to_global(*enu_to_ned(vec3.as_vec3(point_enu_m)))
        return round(lat_deg * 1e7), round(lon_deg * 1e7), float(point_enu_m[2] - self.home_enu_m[2])


def waypoint_indices(trajectory: Trajectory, world: World, spacing_s: float) -> list[int]:
    """Indices of the trajectory samples used as waypoints: every ~spacing_s, last included, legs free."""
    step = max(1, round(spacing_s / (trajectory.t_s[1] - trajectory.t_s[0])))
    chosen = sorted(set(range(0, len(trajectory.t_s), step)) | {len(trajectory.t_s) - 1})
    pos = trajectory.pos_enu_m
    while True:
        starts, ends = np.array(chosen[:-1]), np.array(chosen[1:])
        blocked = ~world.segments_free(pos[starts], pos[ends])
        if not blocked.any():
            return chosen
        if np.any(ends[blocked] - starts[blocked] < 2):
            where = pos[starts[blocked][0]]
            raise UserError(
                f"the mission leg near ({where[0]:.3g}, {where[1]:.3g}, {where[2]:.3g}) is not free even between "
                "adjacent trajectory samples: try a smaller --margin"
            )
        chosen = sorted(set(chosen) | set(((starts[blocked] + ends[blocked]) // 2).tolist()))


def encode_mission(
    trajectory: Trajectory,
    world: World,
    geometry: MissionGeometry,
    spacing_s: float = DEFAULT_WAYPOINT_SPACING_S,
    acceptance_m: float = DEFAULT_ACCEPTANCE_RADIUS_M,
) -> list[MissionItem]:
    """The mission items, seq from 0: NAV_TAKEOFF to the start, (DO_CHANGE_SPEED, NAV_WAYPOINT) pairs, NAV_LAND."""
    items: list[MissionItem] = []
    items.append(_nav(len(items), MavCmd.NAV_TAKEOFF, geometry.global_int(trajectory.pos_enu_m[0])))
    indices = waypoint_indices(trajectory, world, spacing_s)
    for previous, index in itertools.pairwise(indices):
        leg_m = float(np.linalg.norm(trajectory.pos_enu_m[index] - trajectory.pos_enu_m[previous]))
        speed_mps = leg_m / float(trajectory.t_s[index] - trajectory.t_s[previous])
        items.append(_change_speed(len(items), speed_mps))
        items.append(
            _nav(
                len(items), MavCmd.NAV_WAYPOINT, geometry.global_int(trajectory.pos_enu_m[index]), acceptance_m
            )
        )
    items.append(_nav(len(items), MavCmd.NAV_LAND, geometry.global_int(geometry.land_enu_m)))
    return items


def _nav(seq: int, command: int, position: tuple[int, int, float], acceptance_m: float = 0.0) -> MissionItem:
    # NAV_WAYPOINT: hold 0 s, acceptance radius, pass radius 0, yaw unchanged; TAKEOFF and LAND: param4 yaw unchanged.
    param2 = acceptance_m if command == MavCmd.NAV_WAYPOINT else 0.0
    lat_e7, lon_e7, alt_m = position
    return MissionItem(
        seq=seq,
        frame=MavFrame.GLOBAL_RELATIVE_ALT_INT,
        command=command,
        current=int(seq == 0),
        autocontinue=1,
        param1=0.0,
        param2=param2,
        param3=0.0,
        param4=math.nan,
        x=lat_e7,
        y=lon_e7,
        z=alt_m,
    )


def _change_speed(seq: int, speed_mps: float) -> MissionItem:
    return MissionItem(
        seq=seq, frame=MavFrame.MISSION, command=MavCmd.DO_CHANGE_SPEED, current=0, autocontinue=1,
        param1=_SPEED_TYPE_GROUND, param2=speed_mps, param3=_THROTTLE_UNCHANGED, param4=0.0, x=0, y=0, z=0.0,
    )
