"""The world model: map files (ENU metres, z up), inflated-box collision queries, free-space sampling.

    from sim.world import load_map, World
    world = World(load_map("maps/forest.txt"), margin_m=0.5)
    world.segments_free(a, b)
"""

from sim.world.endpoint import check_endpoint, format_point, parse_point, resolve_endpoint
from sim.world.parser import MapError, load_map, parse_map
from sim.world.px4_field import px4_field
from sim.world.types import Block, Box, WorldMap
from sim.world.world import DEFAULT_MARGIN_M, DEFAULT_VEHICLE_HALF_EXTENTS_M, World

__all__ = [
    "DEFAULT_MARGIN_M",
    "DEFAULT_VEHICLE_HALF_EXTENTS_M",
    "Block",
    "Box",
    "MapError",
    "World",
    "WorldMap",
    "check_endpoint",
    "format_point",
    "load_map",
    "parse_map",
    "parse_point",
    "px4_field",
    "resolve_endpoint",
]
