"""MAVSDK-Python's examples/takeoff_and_land.py and telemetry_takeoff_and_land.py, in their steps, with
mavsdk-grpc against the default world: arm, take off, hold, land, and the flight modes on the way."""

import pytest
from mavsdk_grpc.telemetry import FlightMode

from tests.compat.px4_example_flow import Recorder, land, latest, px4_drone, run_flow, step, takeoff

pytestmark = pytest.mark.compat


@pytest.mark.instances(80)
def test_takeoff_and_land() -> None:
    async def flow() -> list[str]:
        async with px4_drone(80) as drone:
            status = Recorder(drone.telemetry.status_text)
            await step(drone.action.arm(), "arm")
            await takeoff(drone)
            await land(drone)
            return [s.text for s in await status.close()]

    texts = run_flow(flow)
    assert not any("denied" in t.lower() or "rejected" in t.lower() for t in texts), texts


@pytest.mark.instances(81)
def test_telemetry_takeoff_and_land() -> None:
    async def flow():
        async with px4_drone(81) as drone:
            modes = Recorder(drone.telemetry.flight_mode, changes_only=True)
            await step(drone.action.arm(), "arm")
            await step(drone.action.set_takeoff_altitude(10.0), "set_takeoff_altitude")
            await takeoff(drone, 10.0)
            peak = await latest(drone.telemetry.position, "position")
            await land(drone, timeout_s=90.0)
            return peak, await modes.close()

    peak, seen = run_flow(flow)
    assert 9.5 < peak.relative_altitude_m < 10.5
    assert FlightMode.TAKEOFF in seen, seen
    assert seen[seen.index(FlightMode.TAKEOFF):][:3] == [FlightMode.TAKEOFF, FlightMode.HOLD, FlightMode.LAND], seen
