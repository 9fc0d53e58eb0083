"""MAVSDK-Python's examples/firmware_version.py and all_params.py with mavsdk-grpc against the default world."""

import pytest

from tests.compat.px4_example_flow import px4_drone, run_flow, step

pytestmark = pytest.mark.compat


@pytest.mark.instances(82)
def test_firmware_version() -> None:
    async def flow():
        async with px4_drone(82) as drone:
            return await step(drone.info.get_version(), "info.get_version")

    version = run_flow(flow)
    # what AUTOPILOT_VERSION.flight_sw_version says, decoded as QGC and MAVSDK do: v1.15.0, official
    assert (version.flight_sw_major, version.flight_sw_minor, version.flight_sw_patch) == (1, 15, 0)


@pytest.mark.instances(83)
def test_all_params() -> None:
    async def flow():
        async with px4_drone(83) as drone:
            return await step(drone.param.get_all_params(), "param.get_all_params", timeout_s=60.0)

    params = run_flow(flow)
    ints = {p.name: p.value for p in params.int_params}
    floats = {p.name: p.value for p in params.float_params}
    assert ints["MAV_SYS_ID"] == 84
    assert floats["MIS_TAKEOFF_ALT"] == pytest.approx(2.5)
    assert len(ints) + len(floats) > 50
