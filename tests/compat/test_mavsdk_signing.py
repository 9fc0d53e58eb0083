"""MAVSDK cannot sign (mavlink-interface.md section 9), but its MAVLink library accepts signed frames: against a
vehicle with a key and the default MAV_SIGN_CFG 1 (signing required on every link but the API link from this
computer) it connects and flies on the vehicle's signed telemetry; once MAV_SIGN_CFG is 2 its commands are dropped."""

import pytest
from mavsdk_grpc.action import ActionError

from tests.compat.px4_example_flow import land, latest, px4_drone, run_flow, step, takeoff

INSTANCE = 146
pytestmark = [pytest.mark.compat, pytest.mark.instances(INSTANCE)]
KEY = bytes(range(40, 72))


def test_mavsdk_flies_with_a_key_set_and_is_refused_once_signing_is_required(tmp_path) -> None:
    key_file = tmp_path / "vehicle.key"
    key_file.write_text(KEY.hex())

    async def flow() -> None:
        async with px4_drone(INSTANCE, extra_args=("--signing-key", str(key_file))) as drone:
            await step(drone.action.arm(), "arm")
            await takeoff(drone)
            await land(drone)
            await step(drone.param.set_param_int("MAV_SIGN_CFG", 2), "MAV_SIGN_CFG 2")
            with pytest.raises(ActionError, match="TIMEOUT"):  # dropped without an answer, as PX4 does
                await step(drone.action.arm(), "arm, unsigned")
            assert not await latest(drone.telemetry.armed, "armed")

    run_flow(flow)
