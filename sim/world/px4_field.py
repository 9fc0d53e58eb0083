"""The world `treehop-autopilot` flies when no map is given: PX4 SITL's open field around its home.

PX4 SITL spawns the vehicle at its default home (47.397742 N, 8.545594 E, 488 m AMSL) in an
empty field, and scripts written against it use absolute coordinates tens to hundreds of
metres from that home in every direction. The field is centred on the home, so a script's
coordinates land where it expects them.
"""

from __future__ import annotations

import numpy as np

from sim.world.types import Box, WorldMap

PX4_FIELD_HALF_WIDTH_M = 600.0
"""Half the side of the square field, m. MAVSDK-Python's examples reach at most 553 m north of home
(mission_raw.py's waypoints), 206 m west (mission_raw.py; goto.py flies 191 m west, 15 m south) and
121 m north (mission_import.py's rally point): 600 m keeps every one of them inside with room to brake."""
PX4_FIELD_HEIGHT_M = 120.0
"""The ceiling, m above the ground: the examples fly at most 50 m up (example-mission.plan) and PX4's
RTL_RETURN_ALT is 60 m; 120 m is the usual legal ceiling for small drones."""
PX4_FIELD_START_ENU_M = (0.0, 0.0, 1.0)
"""The start: above the field's centre, so the vehicle spawns landed at the home."""
PX4_FIELD_NAME = "the default world (PX4 SITL's open field)"


def px4_field() -> WorldMap:
    """PX4 SITL's open field: a boundary of 1200 m x 1200 m x 120 m centred on the start, no blocks.

    ENU metres, the origin at the field's centre on the ground, the start above it. Without
    blocks every collision query is a test against the boundary alone, so the size costs nothing.
    """
    h = PX4_FIELD_HALF_WIDTH_M
    boundary = Box(min_m=np.array((-h, -h, 0.0)), max_m=np.array((h, h, PX4_FIELD_HEIGHT_M)))
    return WorldMap(boundary=boundary, blocks=(), start_enu_m=np.array(PX4_FIELD_START_ENU_M), label=PX4_FIELD_NAME)
