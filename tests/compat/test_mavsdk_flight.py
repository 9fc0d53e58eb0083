"""MAVSDK-Python 4.1 (native asyncio API) flies the real autopilot process: discovery, health, home,
takeoff altitude, arm, takeoff, hold, land, auto-disarm; float and int parameters, a controller change."""

import asyncio
import math
import time

import pytest
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action.action import ActionAsync
from mavsdk.asyncio.plugins.param.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
from mavsdk.plugins.telemetry import FlightMode

from tests.autopilot_process import running_autopilot
from tests.conftest import SHIPPED_MAPS_DIR

INSTANCE = 16
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
TAKEOFF_M = 3.0

pytestmark = [pytest.mark.compat, pytest.mark.instances(INSTANCE)]


async def until(read, accept, timeout_s, what):
    """Poll an async getter (wall-clock bounded) until accept(value); returns the value."""
    deadline = time.monotonic() + timeout_s
    value = None
    while time.monotonic() < deadline:
        value = await read()
        if accept(value):
            return value
        await asyncio.sleep(0.05)
    raise AssertionError(f"{what}: last value {value!r} after {timeout_s} s")


async def fly(api_client_port: int, system_id: int) -> dict:
    results = {}
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpin://0.0.0.0:{api_client_port}")
        drone = await sdk.first_autopilot(timeout_s=10.0)
        assert drone is not None, "MAVSDK found no autopilot"
        tel, action, param = TelemetryAsync(drone), ActionAsync(drone), ParamAsync(drone)

        health = await until(
            tel.health, lambda h: h.is_armable and h.is_home_position_ok and h.is_global_position_ok, 10, "health"
        )
        results["health"] = health
        results["health_all_ok"] = await tel.health_all_ok()
        home = await tel.home()
        results["home"] = home

        await action.set_takeoff_altitude(TAKEOFF_M)
        results["takeoff_alt"] = await action.get_takeoff_altitude()
        results["sys_id"] = await param.get_param_int("MAV_SYS_ID")
        await param.set_param_int("NAV_DLL_ACT", 1)
        results["dll_act"] = await param.get_param_int("NAV_DLL_ACT")
        await param.set_param_int("NAV_DLL_ACT", 0)
        # A controller limit written over MAVLink: the climb rate must obey it at once.
        await param.set_param_float("MPC_Z_VEL_MAX_UP", 0.6)
        results["vel_max_up"] = await param.get_param_float("MPC_Z_VEL_MAX_UP")

        await action.arm()
        await until(tel.armed, bool, 5, "armed")
        await action.takeoff()
        await until(tel.in_air, bool, 10, "in air")
        climb_rates = []

        async def climbing():
            climb_rates.append(-(await tel.position_velocity_ned()).velocity.down_m_s)
            return await tel.position()
        position = await until(climbing, lambda p: p.relative_altitude_m > TAKEOFF_M - 0.3, 30, "takeoff height")
        results["climb_max"] = max(climb_rates)
        await until(tel.flight_mode, lambda m: m == FlightMode.HOLD, 10, "HOLD after takeoff")
        await action.hold()
        await asyncio.sleep(0.5)
        results["hold_alt"] = (await tel.position()).relative_altitude_m
        await action.land()
        await until(tel.in_air, lambda v: not v, 30, "landed")
        await until(tel.armed, lambda v: not v, 10, "auto-disarmed after landing")
        results["landed_alt"] = (await tel.position()).relative_altitude_m
        results["position"] = position
    return results


def test_mavsdk_discovers_checks_health_and_flies_a_hop():
    with running_autopilot(INSTANCE, OPEN_MAP, (5.0, 5.0, 1.5), speedup=10) as ap:
        r = asyncio.run(asyncio.wait_for(fly(ap.api_client_port, ap.system_id), timeout=90))
    h = r["health"]
    assert h.is_gyrometer_calibration_ok and h.is_accelerometer_calibration_ok and h.is_magnetometer_calibration_ok
    assert h.is_local_position_ok and h.is_global_position_ok and h.is_home_position_ok and h.is_armable
    assert r["health_all_ok"]
    assert r["home"].latitude_deg == pytest.approx(47.397742, abs=1e-3) and math.isfinite(r["home"].absolute_altitude_m)
    assert r["takeoff_alt"] == pytest.approx(TAKEOFF_M)
    assert r["sys_id"] == INSTANCE + 1 and r["dll_act"] == 1
    assert r["vel_max_up"] == pytest.approx(0.6)
    # MPC_TKO_SPEED is 1.5 m/s: the written limit held the climb down. The peak is the estimate's, so the
    # controller's overshoot and the estimator's velocity noise ride on the 0.6 m/s (0.78 m/s seen on CI).
    assert 0.3 < r["climb_max"] < 1.0
    assert r["hold_alt"] == pytest.approx(TAKEOFF_M, abs=0.3)
    assert abs(r["landed_alt"]) < 0.2
