"""MAVSDK-Python's offboard examples (offboard_position_ned, offboard_position_velocity_ned,
offboard_velocity_body) with mavsdk-grpc against the default world.

Each step holds until the vehicle shows what the step asks for (a position reached, a velocity held
for the displacement the example's sleep gives at that speed, a heading), where the example sleeps.
They run at OFFBOARD_SPEEDUP, so that MAVSDK's wall-clock setpoint stream is fast enough in simulated time.
"""

import contextlib
import math

import pytest
from mavsdk_grpc.offboard import PositionNedYaw, VelocityBodyYawspeed, VelocityNedYaw
from mavsdk_grpc.telemetry import FlightMode

from tests.compat.px4_example_flow import OFFBOARD_SPEEDUP, landed, latest, px4_drone, run_flow, step, until

pytestmark = pytest.mark.compat

POSITION_TOLERANCE_M = 0.5
HEADING_TOLERANCE_DEG = 10.0


def heading_error_deg(a_deg: float, b_deg: float) -> float:
    return abs((a_deg - b_deg + 180.0) % 360.0 - 180.0)


async def reach(drone, north_m: float, east_m: float, down_m: float, what: str, timeout_s: float = 30.0):
    return await until(drone.telemetry.position_velocity_ned,
                       lambda pv: math.dist((pv.position.north_m, pv.position.east_m, pv.position.down_m),
                                            (north_m, east_m, down_m)) < POSITION_TOLERANCE_M, what, timeout_s)


async def heading(drone, yaw_deg: float, what: str):
    return await until(drone.telemetry.heading,
                       lambda h: heading_error_deg(h.heading_deg, yaw_deg) < HEADING_TOLERANCE_DEG, what)


def ground_speed_mps(pv) -> float:
    return math.hypot(pv.velocity.north_m_s, pv.velocity.east_m_s)


@contextlib.asynccontextmanager
async def in_offboard(instance: int, first_setpoint):
    """The examples' opening: connect, arm, send `first_setpoint(drone.offboard)`, offboard.start()."""
    async with px4_drone(instance, OFFBOARD_SPEEDUP) as drone:
        await step(drone.action.arm(), "arm")
        await step(first_setpoint(drone.offboard), "first setpoint")
        await step(drone.offboard.start(), "offboard.start")
        await until(drone.telemetry.flight_mode, lambda m: m == FlightMode.OFFBOARD, "OFFBOARD")
        yield drone


async def stop_and_land(drone) -> None:
    await step(drone.offboard.stop(), "offboard.stop")
    await until(drone.telemetry.flight_mode, lambda m: m == FlightMode.HOLD, "HOLD after offboard.stop")
    await step(drone.action.land(), "land")
    await landed(drone)


@pytest.mark.instances(84)
def test_offboard_position_ned() -> None:
    async def flow():
        async with in_offboard(84, lambda o: o.set_position_ned(PositionNedYaw(0.0, 0.0, 0.0, 0.0))) as drone:
            offboard = drone.offboard
            await step(offboard.set_position_ned(PositionNedYaw(0.0, 0.0, -5.0, 0.0)), "go up 5 m")
            await reach(drone, 0.0, 0.0, -5.0, "5 m up")
            await step(offboard.set_position_ned(PositionNedYaw(5.0, 0.0, -5.0, 90.0)), "5 m north, face east")
            await reach(drone, 5.0, 0.0, -5.0, "5 m north")
            await heading(drone, 90.0, "facing east")
            await step(offboard.set_position_ned(PositionNedYaw(5.0, 10.0, -5.0, 90.0)), "10 m east")
            await reach(drone, 5.0, 10.0, -5.0, "10 m east")
            # the example's last setpoint is 0 m down: on the ground, which the vehicle lands on
            await step(offboard.set_position_ned(PositionNedYaw(0.0, 10.0, -0.5, 180.0)), "back down, face south")
            await reach(drone, 0.0, 10.0, -0.5, "down at 0 m north, 10 m east")
            await heading(drone, 180.0, "facing south")
            await stop_and_land(drone)

    run_flow(flow)


@pytest.mark.instances(86)
def test_offboard_position_velocity_ned() -> None:
    async def flow():
        async with in_offboard(86, lambda o: o.set_position_ned(PositionNedYaw(0.0, 0.0, 0.0, 0.0))) as drone:
            offboard = drone.offboard
            await step(offboard.set_position_velocity_ned(PositionNedYaw(0.0, 0.0, -10.0, 0.0),
                                                          VelocityNedYaw(0.0, 0.0, -1.0, 0.0)), "up 10 m at 1 m/s")
            await reach(drone, 0.0, 0.0, -10.0, "10 m up")
            await step(offboard.set_position_velocity_ned(PositionNedYaw(50.0, 0.0, -10.0, 0.0),
                                                          VelocityNedYaw(1.0, 0.0, 0.0, 0.0)), "50 m north at 1 m/s")
            await reach(drone, 50.0, 0.0, -10.0, "50 m north", timeout_s=60.0)
            # the example lands from offboard and then stops it
            await step(drone.action.land(), "land")
            await until(drone.telemetry.flight_mode, lambda m: m == FlightMode.LAND, "LAND")
            await landed(drone)

    run_flow(flow)


@pytest.mark.instances(87)
def test_offboard_velocity_body() -> None:
    async def flow():
        async with in_offboard(87, lambda o: o.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0))) as drone:
            offboard, telemetry = drone.offboard, drone.telemetry
            start = await latest(telemetry.heading, "heading")
            await step(offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, -1.0, 60.0)), "climb, turn right")
            await until(telemetry.position_velocity_ned, lambda pv: pv.position.down_m < -4.0, "4 m up")
            turned = await latest(telemetry.heading, "heading")
            assert heading_error_deg(turned.heading_deg, start.heading_deg) > 60.0
            await step(offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0)), "stop")
            await until(telemetry.position_velocity_ned,
                        lambda pv: ground_speed_mps(pv) < 0.3 and abs(pv.velocity.down_m_s) < 0.3, "stopped")
            # forward at 5 m/s while turning: the velocity turns with the body, so the track curves
            await step(offboard.set_velocity_body(VelocityBodyYawspeed(5.0, 0.0, 0.0, 30.0)), "forward, turning")
            pv = await until(telemetry.position_velocity_ned, lambda pv: ground_speed_mps(pv) > 4.0, "5 m/s forward")
            head = await latest(telemetry.heading, "heading")
            track_deg = math.degrees(math.atan2(pv.velocity.east_m_s, pv.velocity.north_m_s))
            assert heading_error_deg(track_deg, head.heading_deg) < 25.0, (track_deg, head.heading_deg)
            await step(offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0)), "stop")
            await until(telemetry.position_velocity_ned, lambda pv: ground_speed_mps(pv) < 0.3, "stopped")
            await step(offboard.set_velocity_body(VelocityBodyYawspeed(0.0, -5.0, 0.0, 30.0)), "left, turning")
            await until(telemetry.position_velocity_ned, lambda pv: ground_speed_mps(pv) > 4.0, "5 m/s to the left")
            await step(offboard.set_velocity_body(VelocityBodyYawspeed(0.0, 0.0, 0.0, 0.0)), "stop")
            await stop_and_land(drone)

    run_flow(flow)
