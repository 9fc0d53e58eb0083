"""MAVSDK-Python's examples/offboard_velocity_ned.py with mavsdk-grpc against the default world: climb, then
2 m/s legs north, south, west and east, each with a heading change, stop, descend, land."""

import pytest
from mavsdk_grpc.offboard import VelocityNedYaw

from tests.compat.px4_example_flow import run_flow, step, until
from tests.compat.test_px4_example_offboard import heading, in_offboard, stop_and_land

pytestmark = [pytest.mark.compat, pytest.mark.instances(85)]


def test_offboard_velocity_ned() -> None:
    async def flow():
        async with in_offboard(85, lambda o: o.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))) as drone:
            offboard = drone.offboard
            # each of the example's 4 s legs at 2 m/s is about 8 m
            await step(offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, -2.0, 0.0)), "climb at 2 m/s")
            await until(drone.telemetry.position_velocity_ned, lambda pv: pv.position.down_m < -7.0, "8 m up")
            legs = [(2.0, 0.0, 90.0, lambda p: p.north_m > 6.0, "north"),
                    (-2.0, 0.0, 270.0, lambda p: p.north_m < -1.0, "south"),
                    (0.0, -2.0, 90.0, lambda p: p.east_m < -6.0, "west"),
                    (0.0, 2.0, 90.0, lambda p: p.east_m > 1.0, "east")]
            for vn, ve, yaw, arrived, name in legs:
                await step(offboard.set_velocity_ned(VelocityNedYaw(vn, ve, 0.0, yaw)), f"fly {name} at 2 m/s")
                pv = await until(drone.telemetry.position_velocity_ned, lambda pv, a=arrived: a(pv.position), name)
                assert abs(pv.velocity.north_m_s - vn) < 0.5 and abs(pv.velocity.east_m_s - ve) < 0.5, pv
            await step(offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 180.0)), "stop, face south")
            await heading(drone, 180.0, "facing south")
            await step(offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 1.0, 0.0)), "descend at 1 m/s")
            await until(drone.telemetry.position_velocity_ned, lambda pv: pv.position.down_m > -4.0, "descended 4 m")
            await stop_and_land(drone)

    run_flow(flow)
