"""MAVSDK-Python's examples/geofence.py with mavsdk-grpc against the default world: upload an inclusion
polygon of +-0.0001 deg around home, then take off and land inside it.

The example also sends an "empty" circle (radius 0 at 0, 0); mavsdk_server 4.0.5 refuses any circle of
radius <= 0 itself (INVALID_ARGUMENT, nothing sent), against PX4 as against treehop, so it is left out."""

import pytest
from mavsdk_grpc.geofence import FenceType, GeofenceData, Point, Polygon

from tests.compat.px4_example_flow import land, latest, px4_drone, run_flow, step, takeoff

pytestmark = [pytest.mark.compat, pytest.mark.instances(93)]


def test_geofence() -> None:
    async def flow():
        async with px4_drone(93) as drone:
            home = await latest(drone.telemetry.home, "home")
            lat, lon = home.latitude_deg, home.longitude_deg
            d = 0.0001
            corners = [Point(lat + dn * d, lon + de * d) for dn, de in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            polygon = Polygon(corners, FenceType.INCLUSION)
            await step(drone.geofence.upload_geofence(GeofenceData([polygon], [])), "upload_geofence")
            await step(drone.action.arm(), "arm")
            await takeoff(drone)
            await land(drone)

    run_flow(flow)
