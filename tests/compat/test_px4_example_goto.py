"""MAVSDK-Python's examples/goto.py with mavsdk-grpc against the default world: take off, goto_location
with an absolute (AMSL) altitude 20 m above home, about 190 m west of PX4's default home, arrive, land."""

import pytest

from tests.compat.px4_example_flow import horizontal_distance_m, land, latest, px4_drone, run_flow, step, takeoff, until

TARGET_LAT_DEG, TARGET_LON_DEG = 47.397606, 8.543060
ABOVE_HOME_M = 20.0
ARRIVED_M = 1.0

pytestmark = [pytest.mark.compat, pytest.mark.instances(91)]


def test_goto() -> None:
    async def flow():
        async with px4_drone(91) as drone:
            home = await latest(drone.telemetry.home, "home")
            await step(drone.action.arm(), "arm")
            await takeoff(drone)
            target_amsl_m = home.absolute_altitude_m + ABOVE_HOME_M
            await step(drone.action.goto_location(TARGET_LAT_DEG, TARGET_LON_DEG, target_amsl_m, 0.0), "goto_location")
            arrived = await until(drone.telemetry.position,
                                  lambda p: horizontal_distance_m(p, TARGET_LAT_DEG, TARGET_LON_DEG) < ARRIVED_M
                                  and abs(p.absolute_altitude_m - target_amsl_m) < 0.5, "arrived", timeout_s=90.0)
            await land(drone, timeout_s=90.0)
            return home, arrived

    home, arrived = run_flow(flow, timeout_s=240.0)
    assert arrived.relative_altitude_m == pytest.approx(ABOVE_HOME_M, abs=0.5)
    assert horizontal_distance_m(home, TARGET_LAT_DEG, TARGET_LON_DEG) > 180.0
