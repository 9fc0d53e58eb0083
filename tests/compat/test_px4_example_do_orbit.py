"""MAVSDK-Python's examples/do_orbit.py with mavsdk-grpc against the default world: take off, orbit 10 m
around a point about 55 m north-west of home at 2 m/s, 10 m above the ground, facing the centre; return."""

import math

import pytest
from mavsdk_grpc.action import OrbitYawBehavior
from mavsdk_grpc.telemetry import FlightMode

from tests.compat.px4_example_flow import (
    landed,
    latest,
    north_east_of_home_m,
    px4_drone,
    run_flow,
    step,
    takeoff,
    until,
)

CENTRE_LAT_DEG, CENTRE_LON_DEG = 47.398036222362471, 8.5450146439425509
RADIUS_M, SPEED_MPS = 10.0, 2.0

pytestmark = [pytest.mark.compat, pytest.mark.instances(92)]


def from_centre(position) -> tuple[float, float]:
    """(distance m, bearing deg) of a telemetry Position from the orbit's centre."""
    n, e = north_east_of_home_m(position.latitude_deg, position.longitude_deg)
    cn, ce = north_east_of_home_m(CENTRE_LAT_DEG, CENTRE_LON_DEG)
    return math.hypot(n - cn, e - ce), math.degrees(math.atan2(e - ce, n - cn))


def test_do_orbit() -> None:
    async def flow():
        async with px4_drone(92) as drone:
            position = await latest(drone.telemetry.position, "position")
            orbit_height = position.absolute_altitude_m + 10
            await step(drone.action.arm(), "arm")
            await takeoff(drone)
            await step(drone.action.do_orbit(radius_m=RADIUS_M, velocity_ms=SPEED_MPS,
                                             yaw_behavior=OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER,
                                             latitude_deg=CENTRE_LAT_DEG, longitude_deg=CENTRE_LON_DEG,
                                             absolute_altitude_m=orbit_height), "do_orbit")
            on_circle = await until(drone.telemetry.position,
                                    lambda p: abs(from_centre(p)[0] - RADIUS_M) < 1.0
                                    and abs(p.absolute_altitude_m - orbit_height) < 0.5, "on the circle", 60.0)
            start_bearing = from_centre(on_circle)[1]
            # a quarter turn further round, clockwise (positive radius), still on the circle
            later = await until(drone.telemetry.position,
                                lambda p: (from_centre(p)[1] - start_bearing) % 360.0 > 90.0, "quarter turn", 60.0)
            heading = await latest(drone.telemetry.heading, "heading")
            await step(drone.action.return_to_launch(), "return_to_launch")
            await until(drone.telemetry.flight_mode, lambda m: m == FlightMode.RETURN_TO_LAUNCH, "RTL")
            await landed(drone, timeout_s=120.0)
            return later, heading

    later, heading = run_flow(flow, timeout_s=300.0)
    distance_m, bearing_deg = from_centre(later)
    assert abs(distance_m - RADIUS_M) < 1.0
    facing_centre_deg = (bearing_deg + 180.0) % 360.0
    assert abs((heading.heading_deg - facing_centre_deg + 180.0) % 360.0 - 180.0) < 15.0
