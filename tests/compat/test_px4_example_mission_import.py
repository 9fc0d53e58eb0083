"""MAVSDK-Python's examples/mission_import.py with mavsdk-grpc against the default world: import a QGC plan
(the coordinates of the example's example-mission.plan: a takeoff, three waypoints 50 m up, RTL, and two rally
points), upload the mission and the rally points; then fly the mission to its return and landing."""

import json

import pytest

from tests.compat.px4_example_flow import horizontal_distance_m, landed, latest, px4_drone, run_flow, step

PLANNED_HOME = (47.397763168426465, 8.545600849401296)
WAYPOINTS = [(47.39871817095695, 8.545497855290222), (47.398700886684885, 8.544924200005596),
             (47.39774277601443, 8.544925937372682)]
RALLY_POINTS = [(47.3975777095593, 8.545262530782963), (47.39882862292046, 8.545234383318984)]
ALT_M = 50.0
NAV_TAKEOFF, NAV_WAYPOINT, NAV_RETURN_TO_LAUNCH = 22, 16, 20
FRAME_MISSION, FRAME_GLOBAL_RELATIVE_ALT = 2, 3

pytestmark = [pytest.mark.compat, pytest.mark.instances(90)]


def plan_json() -> dict:
    """A QGroundControl .plan with the example plan's items, written here from its coordinates."""
    def item(number: int, command: int, frame: int, params: list) -> dict:
        return {"autoContinue": True, "command": command, "doJumpId": number, "frame": frame, "params": params,
                "type": "SimpleItem"}

    items = [item(1, NAV_TAKEOFF, FRAME_GLOBAL_RELATIVE_ALT, [0, 0, 0, None, *PLANNED_HOME, ALT_M])]
    items += [item(i + 2, NAV_WAYPOINT, FRAME_GLOBAL_RELATIVE_ALT, [0, 0, 0, None, lat, lon, ALT_M])
              for i, (lat, lon) in enumerate(WAYPOINTS)]
    items.append(item(len(items) + 1, NAV_RETURN_TO_LAUNCH, FRAME_MISSION, [0, 0, 0, 0, 0, 0, 0]))
    return {
        "fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "mission": {"cruiseSpeed": 15, "firmwareType": 12, "hoverSpeed": 5, "items": items,
                    "plannedHomePosition": [*PLANNED_HOME, 488], "vehicleType": 2, "version": 2},
        "rallyPoints": {"points": [[lat, lon, 0] for lat, lon in RALLY_POINTS], "version": 2},
    }


def test_mission_import(tmp_path) -> None:
    plan_path = tmp_path / "example-mission.plan"
    plan_path.write_text(json.dumps(plan_json(), indent=2))

    async def flow():
        async with px4_drone(90) as drone:
            imported = await step(drone.mission_raw.import_qgroundcontrol_mission(str(plan_path)), "import")
            await step(drone.mission_raw.upload_mission(imported.mission_items), "mission_raw.upload_mission")
            await step(drone.mission_raw.upload_rally_points(imported.rally_items), "mission_raw.upload_rally_points")
            home = await latest(drone.telemetry.home, "home")
            await step(drone.action.arm(), "arm")
            await step(drone.mission_raw.start_mission(), "mission_raw.start_mission")
            await landed(drone, timeout_s=240.0)
            final = await latest(drone.telemetry.position, "position")
            return imported, home, final

    imported, home, final = run_flow(flow, timeout_s=360.0)
    assert len(imported.mission_items) == 5 and len(imported.rally_items) == 2
    assert horizontal_distance_m(final, home.latitude_deg, home.longitude_deg) < 1.0
