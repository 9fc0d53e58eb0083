"""MAVSDK-Python's examples/mission.py and mission_raw.py with mavsdk-grpc against the default world, with
the examples' own absolute coordinates (tens to hundreds of metres north and west of PX4's default home)."""

import math

import pytest
from mavsdk_grpc import mission_raw
from mavsdk_grpc.mission import MissionItem, MissionPlan
from mavsdk_grpc.telemetry import FlightMode

from tests.compat.px4_example_flow import (
    Recorder,
    horizontal_distance_m,
    land,
    landed,
    latest,
    north_east_of_home_m,
    px4_drone,
    run_flow,
    step,
    takeoff,
    until,
)

pytestmark = pytest.mark.compat

NAN = float("nan")
MISSION_WAYPOINTS = [(47.398039859999997, 8.5455725400000002), (47.398036222362471, 8.5450146439425509),
                     (47.397825620791885, 8.5450092830163271)]
MISSION_ALT_M = 25.0
PASSED_M = 2.0
"""How near a fly-through waypoint the track must pass (PX4 turns inside its acceptance radius)."""


def mission_item(lat_deg: float, lon_deg: float) -> MissionItem:
    """As the example builds it: 25 m above home, 10 m/s, fly-through, everything else unset."""
    return MissionItem(lat_deg, lon_deg, MISSION_ALT_M, 10, True, NAN, NAN, MissionItem.CameraAction.NONE,
                       NAN, NAN, NAN, NAN, NAN, MissionItem.VehicleAction.NONE)


@pytest.mark.instances(88)
def test_mission() -> None:
    async def flow():
        async with px4_drone(88) as drone:
            home = await latest(drone.telemetry.home, "home")
            await step(drone.mission.set_return_to_launch_after_mission(True), "set_return_to_launch_after_mission")
            await step(drone.mission.upload_mission(MissionPlan([mission_item(*p) for p in MISSION_WAYPOINTS])),
                       "upload_mission")
            modes = Recorder(drone.telemetry.flight_mode, changes_only=True)
            track = Recorder(drone.telemetry.position)
            await step(drone.action.arm(), "arm")
            await step(drone.mission.start_mission(), "start_mission")
            await until(drone.mission.mission_progress, lambda p: p.total == 3 and p.current == 3,
                        "mission progress 3/3", timeout_s=90.0)
            await landed(drone, timeout_s=120.0)   # return to launch after the mission, then land
            return home, await modes.close(), await track.close()

    home, modes, track = run_flow(flow, timeout_s=300.0)
    for lat, lon in MISSION_WAYPOINTS:
        nearest = min(track, key=lambda p: horizontal_distance_m(p, lat, lon))
        assert horizontal_distance_m(nearest, lat, lon) < PASSED_M
        assert nearest.relative_altitude_m == pytest.approx(MISSION_ALT_M, abs=1.0)
    assert FlightMode.MISSION in modes and FlightMode.RETURN_TO_LAUNCH in modes, modes
    assert modes.index(FlightMode.MISSION) < modes.index(FlightMode.RETURN_TO_LAUNCH)
    assert horizontal_distance_m(track[-1], home.latitude_deg, home.longitude_deg) < 1.0


RAW_WAYPOINTS = [(47.40271757, 8.54285027), (47.40271757, 8.54361892)]


def raw_item(seq: int, lat_deg: float, lon_deg: float) -> mission_raw.MissionItem:
    """As the example builds it: frame 3 (global, relative altitude), command 16 (waypoint), 10 m acceptance, 30 m."""
    return mission_raw.MissionItem(seq, 3, 16, 1 if seq == 0 else 0, 1, 0, 10, 0, NAN,
                                   int(lat_deg * 10**7), int(lon_deg * 10**7), 30.0, 0)


@pytest.mark.instances(89)
def test_mission_raw() -> None:
    # the example uploads two waypoints about 550 m north and 150-200 m west of home; this flies them too
    async def flow():
        async with px4_drone(89) as drone:
            items = [raw_item(i, *p) for i, p in enumerate(RAW_WAYPOINTS)]
            await step(drone.mission_raw.upload_mission(items), "mission_raw.upload_mission")
            downloaded = await step(drone.mission_raw.download_mission(), "mission_raw.download_mission")
            await step(drone.action.arm(), "arm")
            await takeoff(drone)
            await step(drone.mission_raw.start_mission(), "mission_raw.start_mission")
            last = await until(drone.mission_raw.mission_progress, lambda p: p.current == 2, "mission progress 2/2",
                               timeout_s=120.0)
            position = await latest(drone.telemetry.position, "position")
            await land(drone, timeout_s=120.0)
            return items, downloaded, last, position

    items, downloaded, last, position = run_flow(flow, timeout_s=360.0)
    assert [(i.x, i.y, i.z, i.command) for i in downloaded] == [(i.x, i.y, i.z, i.command) for i in items]
    assert last.total == 2
    north_m, _ = north_east_of_home_m(position.latitude_deg, position.longitude_deg)
    assert north_m > 500.0 and math.isclose(position.relative_altitude_m, 30.0, abs_tol=1.0)
