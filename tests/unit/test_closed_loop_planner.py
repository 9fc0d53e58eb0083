"""The cascade flying the planner's own trajectories through shipped maps, with crash detection on."""

import pytest

from autopilot.params import ParamStore
from gcs.planning import plan_flight
from sim.quadrotor import load_vehicle
from sim.world import World, load_map
from tests.conftest import SHIPPED_MAPS_DIR
from tools.closed_loop import SampledReference, track

pytestmark = pytest.mark.unit


@pytest.mark.parametrize("map_name", ["window"])  # walls, a window and beams: a climb, a pass and a duck
def test_tracks_a_planned_trajectory_without_touching_anything(map_name):
    world_map = load_map(SHIPPED_MAPS_DIR / f"{map_name}.txt")
    plan = plan_flight(world_map, world_map.start_enu_m, world_map.goal_enu_m)
    t = plan.trajectory
    reference = SampledReference(t.t_s, t.pos_enu_m, t.vel_enu_mps, t.acc_enu_mps2)
    vehicle = load_vehicle("tello")
    result = track(reference, vehicle, ParamStore.default(vehicle), World(world_map))
    assert result.crash is None
    assert result.rms_error_m <= 0.10
    assert result.max_error_m <= 0.30
