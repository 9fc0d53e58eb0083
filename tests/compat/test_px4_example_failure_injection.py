"""MAVSDK-Python's examples/failure_injection.py with mavsdk-grpc against the default world: enable failure
injection (SYS_FAILURE_EN), take off, climb 20 m with goto_location, switch the GPS off, land.

As in PX4 SITL the injection is accepted (FailureResult SUCCESS) and the GPS falls silent: gps_info shows no
fix, and the estimator dead-reckons until its position is no longer valid (EKF2_NOAID_TOUT, 5 s), which MAVSDK's
health shows as is_global_position_ok false. FAILURE_TYPE_OK brings it back. Once SYS_FAILURE_EN is 0 again,
as the example ends, the next injection is refused (mavsdk_server reads SYS_FAILURE_EN itself and answers
DISABLED; treehop would answer DENIED)."""

import pytest
from mavsdk_grpc.failure import FailureError, FailureResult, FailureType, FailureUnit
from mavsdk_grpc.telemetry import FixType

from tests.compat.px4_example_flow import land, latest, px4_drone, run_flow, step, takeoff, until

pytestmark = [pytest.mark.compat, pytest.mark.instances(94)]


async def injected(drone, unit, kind, what):
    try:
        await step(drone.failure.inject(unit, kind, instance=0), what)
    except FailureError as error:
        return error._result.result
    return FailureResult.Result.SUCCESS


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
            answers = [await injected(drone, FailureUnit.SENSOR_GPS, FailureType.OFF, "inject GPS off")]
            await until(drone.telemetry.gps_info, lambda g: g.fix_type == FixType.NO_FIX, "no GPS fix")
            await until(drone.telemetry.health, lambda h: not h.is_global_position_ok, "global position lost")
            answers.append(await injected(drone, FailureUnit.SENSOR_GPS, FailureType.OK, "inject GPS ok"))
            await until(drone.telemetry.health, lambda h: h.is_global_position_ok, "global position back")
            await step(drone.param.set_param_int("SYS_FAILURE_EN", 0), "set SYS_FAILURE_EN 0")
            answers.append(await injected(drone, FailureUnit.SENSOR_GPS, FailureType.OFF, "inject GPS off again"))
            health = await latest(drone.telemetry.health, "health")
            await land(drone, timeout_s=120.0)
            return answers, health

    answers, health = run_flow(flow, timeout_s=240.0)
    assert answers[:2] == [FailureResult.Result.SUCCESS, FailureResult.Result.SUCCESS]
    assert answers[2] in (FailureResult.Result.DISABLED, FailureResult.Result.DENIED)
    assert health.is_global_position_ok  # the refused injection changed nothing: it landed on GPS
