"""MAVSDK-Python's examples/failure_injection.py with mavsdk-grpc against the default world: enable failure
injection (SYS_FAILURE_EN), take off, climb 20 m with goto_location, switch the GPS off, land.

treehop does not simulate sensor failures yet, so the GPS-off request gets PX4's answer for a failure its
simulator does not produce: MAV_RESULT_UNSUPPORTED (mavsdk: FailureResult UNSUPPORTED), and the vehicle flies
on. With SYS_FAILURE_EN 0 PX4 denies every injection; the example's flow ends by switching it off again, after
which the same request is refused before it reaches the vehicle (mavsdk_server reads SYS_FAILURE_EN itself)."""

import pytest
from mavsdk_grpc.failure import FailureError, FailureResult, FailureType, FailureUnit

from tests.compat.px4_example_flow import land, latest, px4_drone, run_flow, step, takeoff, until

pytestmark = [pytest.mark.compat, pytest.mark.instances(94)]


def test_failure_injection() -> None:
    async def flow():
        async with px4_drone(94) as drone:
            await step(drone.param.set_param_int("SYS_FAILURE_EN", 1), "set SYS_FAILURE_EN 1")
            assert await step(drone.param.get_param_int("SYS_FAILURE_EN"), "read SYS_FAILURE_EN") == 1
            await step(drone.action.arm(), "arm")
            await takeoff(drone)
            p = await latest(drone.telemetry.position, "position")
            await step(drone.action.goto_location(p.latitude_deg, p.longitude_deg, p.absolute_altitude_m + 20.0, 0),
                       "goto_location 20 m up")
            await until(drone.telemetry.position, lambda q: q.absolute_altitude_m > p.absolute_altitude_m + 19.5,
                        "20 m higher", timeout_s=60.0)
            try:
                await step(drone.failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, instance=0), "inject GPS off")
            except FailureError as error:
                answer = error._result.result
            else:
                answer = FailureResult.Result.SUCCESS
            health = await latest(drone.telemetry.health, "health")
            await step(drone.param.set_param_int("SYS_FAILURE_EN", 0), "set SYS_FAILURE_EN 0")
            await land(drone, timeout_s=120.0)
            return answer, health

    answer, health = run_flow(flow, timeout_s=240.0)
    assert answer == FailureResult.Result.UNSUPPORTED
    assert health.is_global_position_ok  # nothing failed: the vehicle flew on and landed
