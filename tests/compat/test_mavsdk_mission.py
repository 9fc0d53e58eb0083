"""MAVSDK-Python 4.1 (native asyncio API) and its mission plugin against the real autopilot.

Upload a takeoff and three fly-through waypoints with speeds, with return-to-launch after the
mission; download it equal; start it; follow mission_progress to the end; then the vehicle
returns to launch, lands and disarms near home.
"""

import asyncio
import contextlib
import math

import pytest
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action.action import ActionAsync
from mavsdk.asyncio.plugins.mission.mission import MissionAsync, MissionItem, MissionPlan
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

from sim.geodesy import DEFAULT_HOME, LocalProjection
from tests.autopilot_process import ORIGIN_AT_DEFAULT_HOME, running_autopilot
from tests.conftest import SHIPPED_MAPS_DIR

INSTANCE = 27
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
START = (5.0, 5.0, 1.5)
ALT_M = 2.5
WAYPOINTS_NE_M = [(9.0, 5.0), (13.0, 5.5), (16.0, 7.0)]  # NED from the map origin, clear of the map's blocks
FLIGHT_TIMEOUT_S = 90.0

pytestmark = [pytest.mark.compat, pytest.mark.instances(INSTANCE)]


def mission_plan(projection: LocalProjection, home_ne_m: tuple[float, float]) -> MissionPlan:
    def item(ne, **kwargs) -> MissionItem:
        lat, lon, _ = projection.to_global(ne[0], ne[1], 0.0)
        return MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=ALT_M, **kwargs)

    items = [
        item(home_ne_m, vehicle_action=MissionItem.VehicleAction.TAKEOFF, is_fly_through=False, acceptance_radius_m=0.5)
    ]
    items += [item(ne, speed_m_s=2.0, is_fly_through=i < len(WAYPOINTS_NE_M) - 1, acceptance_radius_m=0.5)
              for i, ne in enumerate(WAYPOINTS_NE_M)]
    return MissionPlan(items)


def same_item(a: MissionItem, b: MissionItem) -> bool:
    return (
        math.isclose(a.latitude_deg, b.latitude_deg, abs_tol=1e-6)
        and math.isclose(a.longitude_deg, b.longitude_deg, abs_tol=1e-6)
        and math.isclose(a.relative_altitude_m, b.relative_altitude_m, abs_tol=1e-3)
        and a.vehicle_action == b.vehicle_action
        and a.is_fly_through == b.is_fly_through
        and (
            math.isnan(a.speed_m_s) and math.isnan(b.speed_m_s) or math.isclose(a.speed_m_s, b.speed_m_s, abs_tol=1e-4)
        )
    )


@contextlib.asynccontextmanager
async def connected(port: int):
    """(drone, its home as a PositionVelocityNed) once MAVSDK sees the autopilot and a valid local position."""
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        assert drone is not None, "MAVSDK found no autopilot"
        async for home in TelemetryAsync(drone).subscribe_position_velocity_ned():
            if math.isfinite(home.position.north_m):
                break
        yield drone, home


async def fly(port: int) -> dict:
    async with connected(port) as (drone, home):
        mission, action, telemetry = MissionAsync(drone), ActionAsync(drone), TelemetryAsync(drone)
        plan = mission_plan(LocalProjection(*DEFAULT_HOME), (home.position.north_m, home.position.east_m))
        await mission.set_return_to_launch_after_mission(True)
        await mission.upload_mission(plan)
        downloaded = await mission.download_mission()
        await action.arm()
        await mission.start_mission()
        progress_seen = []
        async with asyncio.timeout(FLIGHT_TIMEOUT_S):
            async for progress in mission.subscribe_mission_progress():
                progress_seen.append((progress.current, progress.total))
                if progress.total and progress.current == progress.total:
                    break
            finished = await mission.is_mission_finished()
            async for mode in telemetry.subscribe_flight_mode():
                if mode.name == "RETURN_TO_LAUNCH":
                    break
            async for armed in telemetry.subscribe_armed():
                if not armed:
                    break
        landed = await telemetry.position_velocity_ned()
        return {"plan": plan, "downloaded": downloaded, "progress": progress_seen, "finished": finished,
                "home": home.position, "landed": landed.position}


def test_mavsdk_mission_upload_download_fly_and_return_to_launch():
    with running_autopilot(INSTANCE, OPEN_MAP, START, speedup=5, extra_args=ORIGIN_AT_DEFAULT_HOME) as ap:
        run = asyncio.run(fly(ap.api_client_port))
    plan, downloaded = run["plan"].mission_items, run["downloaded"].mission_items
    assert len(downloaded) == len(plan) and all(same_item(a, b) for a, b in zip(plan, downloaded, strict=True))
    assert run["finished"]
    currents = [current for current, _ in run["progress"]]
    assert currents == sorted(currents) and currents[-1] == len(plan) and run["progress"][-1][1] == len(plan)
    home, landed = run["home"], run["landed"]
    assert math.hypot(landed.north_m - home.north_m, landed.east_m - home.east_m) < 1.0
