"""Where an interrupted flight can come down: a point whose column to the surface below is free (pure).

A land command descends straight down from wherever the vehicle stops, which beside a wall or under
a window scrapes the obstacle. The ground station knows the world, so before landing it looks for a
point whose descent keeps the margin: the vehicle's own position, else the nearest earlier point of
the planned trajectory (already flown, so free at flight height) that the vehicle can reach in a
straight free line. ENU metres.
"""

import numpy as np

from sim.world import World

_ABOVE_SURFACE_M = 1e-3  # end the column check just above the inflated surface: touching counts as a collision


def descent_is_free(world: World, point_enu_m: np.ndarray) -> bool:
    """A straight descent from `point_enu_m` keeps the margin: the vehicle's footprint grown by the margin
    rests on one flat surface (no edge, sill or wall top under it), and the column down to it is free."""
    x, y, z = (float(v) for v in point_enu_m)
    reach_x, reach_y, _ = world.inflation_m
    surface_m = world.world_map.support_height_m(x, y, z, reach_x, reach_y)
    probes = ((0.0, 0.0), (-reach_x, -reach_y), (-reach_x, reach_y), (reach_x, -reach_y), (reach_x, reach_y))
    if any(world.world_map.support_height_m(x + dx, y + dy, z) != surface_m for dx, dy in probes):
        return False
    bottom_m = max(surface_m + world.inflation_m[2], float(world.free_min_m[2])) + _ABOVE_SURFACE_M
    if z <= bottom_m:
        return world.point_free((x, y, z))
    return world.segment_free(np.array([x, y, z]), np.array([x, y, bottom_m]))


def landing_spot(world: World, vehicle_enu_m: np.ndarray, trajectory_enu_m: np.ndarray) -> np.ndarray | None:
    """Where to descend from: `vehicle_enu_m` itself when its descent is free, else the latest trajectory
    sample (N, 3) at or before the vehicle's progress with a free descent and a straight line from the
    vehicle that its box can fly; None when there is none (the vehicle then lands where it is)."""
    vehicle = np.asarray(vehicle_enu_m, dtype=float)
    if descent_is_free(world, vehicle):
        return vehicle
    # The vehicle may be inside the margin (tracking error, braking), so the way there only has to keep
    # the vehicle's box itself off the obstacles.
    body_only = World(world.world_map, 0.0, world.vehicle_half_extents_m)
    trajectory = np.asarray(trajectory_enu_m, dtype=float)
    progress = int(np.argmin(np.linalg.norm(trajectory - vehicle, axis=1)))
    for sample in trajectory[progress::-1]:
        if descent_is_free(world, sample) and body_only.segment_free(vehicle, sample):
            return sample
    return None
