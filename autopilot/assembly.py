"""One vehicle put together as treehop-autopilot runs it, without sockets or files (pure).

    spawn = spawn_point(world_map, vehicle_params, start_enu_m)        # UserError for a bad start
    vehicle, mission = assemble_vehicle(spawn, store, origin, system_id, rates, yaw_rad, window_us, seed)

`autopilot/main.py` builds its vehicle with these, then adds the links, logs and state folder;
the in-process flights of a sweep use the same two calls, so a swept flight is the same vehicle.
"""

from collections.abc import Mapping
from dataclasses import dataclass

from autopilot.failure.schedule import FailureSpec
from autopilot.flight_area import FlightArea
from autopilot.mission.component import MissionService
from autopilot.mission.geometry import MissionFrames, NedBox
from autopilot.offboard import OffboardInput
from autopilot.params import ParamStore
from autopilot.vehicle import Vehicle
from sim.frames import enu_to_ned
from sim.geodesy import LocalProjection
from sim.quadrotor import QuadrotorSim, VehicleParams
from sim.world import World, WorldMap, check_endpoint

CEILING_CLEARANCE_M = 0.5


@dataclass(frozen=True, slots=True)
class Spawn:
    """Where the vehicle starts: landed on the surface below the start (ENU metres), its box centre in NED."""

    world: World  # margin 0: the vehicle's own box against the raw blocks
    vehicle_params: VehicleParams
    start_enu_m: tuple[float, float, float]
    ground_m: float
    spawn_ned_m: tuple[float, float, float]

    @property
    def ground_ned_m(self) -> tuple[float, float, float]:
        x, y, _ = self.start_enu_m
        return enu_to_ned((x, y, self.ground_m))


def spawn_point(world_map: WorldMap, vehicle_params: VehicleParams, start_enu_m) -> Spawn:
    """The spawn below `start_enu_m`; UserError when the start is outside, in or too near an obstacle."""
    world = World(world_map, margin_m=0.0, vehicle_half_extents_m=vehicle_params.box_half_extents_m)
    check_endpoint(world, start_enu_m, "start")
    hx, hy, hz = vehicle_params.box_half_extents_m
    x, y, z = (float(v) for v in start_enu_m)
    ground_m = world_map.support_height_m(x, y, z, hx, hy)
    return Spawn(world, vehicle_params, (x, y, z), ground_m, enu_to_ned((x, y, ground_m + hz)))


def assemble_vehicle(spawn: Spawn, store: ParamStore, origin: LocalProjection, system_id: int,
                     link_rates_hz: list[Mapping[int, float]], yaw_rad: float, retransmit_window_us: int,
                     seed: int, failures_at: tuple[FailureSpec, ...] = ()) -> tuple[Vehicle, MissionService]:
    """The vehicle with its mission and offboard components attached, flying in the spawn's world;
    `failures_at` are `--fail`'s failures.

    `store` is ParamStore.default(spawn.vehicle_params) with whatever the caller set (wind, parameter files)."""
    world, world_map = spawn.world, spawn.world.world_map
    hz = spawn.vehicle_params.box_half_extents_m[2]
    sim = QuadrotorSim(spawn.vehicle_params, world, spawn.spawn_ned_m, yaw_rad=yaw_rad)
    ceiling_down = -(float(world_map.boundary.max_m[2]) - hz - CEILING_CLEARANCE_M)
    # the walls and ceiling less the vehicle's half extents; the floor itself, where a landed vehicle's
    # setpoint is (MAVSDK's offboard examples start from the setpoint (0, 0, 0))
    floor_enu_m = (float(world.free_min_m[0]), float(world.free_min_m[1]), float(world_map.boundary.min_m[2]))
    area = FlightArea(NedBox.from_enu(floor_enu_m, world.free_max_m))
    vehicle = Vehicle(sim, store, origin, system_id, link_rates_hz, ceiling_down,
                      retransmit_window_us=retransmit_window_us, seed=seed, flight_area=area, failures_at=failures_at)
    frames = MissionFrames(vehicle.origin, vehicle.origin.ref_alt_m - vehicle.commander.home.pos_ned_m[2],
                           NedBox.from_enu(world_map.boundary.min_m, world_map.boundary.max_m))
    mission = MissionService(frames, store, system_id, fence=vehicle.fence_store)
    vehicle.attach_mission(mission)
    wire_mission_checks(vehicle, mission)
    vehicle.commander.mission_takes_off = mission.takes_off
    vehicle.home_listeners.append(lambda home: frames.move_home(origin.ref_alt_m - home.pos_ned_m[2]))
    vehicle.attach_offboard(OffboardInput(system_id, 1, frames, store, vehicle.geofence))
    return vehicle, mission


def wire_mission_checks(vehicle: Vehicle, mission: MissionService) -> None:
    """The geofence checks of the mission: before arming and AUTO.MISSION (the stored mission) and at upload."""
    preflight = vehicle.commander.preflight
    preflight.mission_positions = mission.positions
    mission.server.feasibility = lambda items: preflight.mission_problem(mission.positions(items))
