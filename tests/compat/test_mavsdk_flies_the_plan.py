"""MAVSDK-Python flies treehop's plan instead of treehop-gcs: its QGC .plan importer, its mission upload, to the end."""

import asyncio
import json
import math
import subprocess
import sys

import pytest
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action.action import ActionAsync
from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

from sim.geodesy import LocalProjection
from sim.world import load_map
from tests.autopilot_process import running_autopilot
from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR

INSTANCE = 50
MAP = SHIPPED_MAPS_DIR / "forest.txt"
FLIGHT_TIMEOUT_S = 120.0
GOAL_TOLERANCE_M = 0.8

pytestmark = [pytest.mark.compat, pytest.mark.instances(INSTANCE)]


async def fly_plan(plan_path, api_port: int) -> tuple[float, float]:
    """Upload the .plan's items with MAVSDK, arm, start, follow progress to the end and the landing."""
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{api_port}")
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        assert drone is not None, "MAVSDK found no autopilot"
        mission, action, telemetry = MissionRawAsync(drone), ActionAsync(drone), TelemetryAsync(drone)
        imported = await mission.import_qgroundcontrol_mission(str(plan_path))
        await mission.upload_mission(imported.mission_items)
        downloaded = await mission.download_mission()
        assert len(downloaded) == len(imported.mission_items)
        await action.arm()
        await mission.start_mission()
        async with asyncio.timeout(FLIGHT_TIMEOUT_S):
            async for progress in mission.subscribe_mission_progress():
                if progress.total and progress.current >= progress.total - 1:
                    break
            async for in_air in telemetry.subscribe_in_air():
                if not in_air:
                    break
        position = await telemetry.position()
        return position.latitude_deg, position.longitude_deg


def test_mavsdk_uploads_and_flies_the_plan_to_the_goal(tmp_path) -> None:
    planned = subprocess.run([sys.executable, "-m", "gcs", "plan", str(MAP), "-o", str(tmp_path), "--seed", "2"],
                             cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=120)
    assert planned.returncode == 0, planned.stderr
    plan_json = json.loads((tmp_path / "plan.json").read_text())
    world_map = load_map(MAP)
    # `treehop-gcs plan` writes the mission with the map's origin at its --home: the vehicle's map goes there too
    origin = ("--origin", ",".join(repr(v) for v in plan_json["origin"]))
    with running_autopilot(INSTANCE, MAP, tuple(world_map.start_enu_m), speedup=20, run_dir=tmp_path / "ap",
                           extra_args=origin) as ap:
        lat_deg, lon_deg = asyncio.run(fly_plan(tmp_path / "mission.plan", ap.api_client_port))

    north_m, east_m, _ = LocalProjection(*plan_json["origin"]).to_local(lat_deg, lon_deg, 0.0)
    goal_x, goal_y, _ = plan_json["goal_enu_m"]
    assert math.hypot(east_m - goal_x, north_m - goal_y) < GOAL_TOLERANCE_M
