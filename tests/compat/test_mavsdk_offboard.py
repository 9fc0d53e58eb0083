"""MAVSDK-Python 4.1 offboard plugin: set_position_ned, start, and the vehicle reaches the target within 0.3 m.

MAVSDK streams its setpoint at 20 Hz of wall time, so the autopilot runs at speedup 4 here:
5 Hz of simulated time keeps the stream above PX4's 2 Hz and well inside COM_OF_LOSS_T.
"""

import asyncio
import math

import pytest
from mavsdk.asyncio.plugins.action.action import ActionAsync
from mavsdk.asyncio.plugins.offboard.offboard import OffboardAsync, PositionNedYaw
from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

from tests.autopilot_process import running_autopilot
from tests.compat.test_mavsdk_mission import connected
from tests.conftest import SHIPPED_MAPS_DIR

INSTANCE = 29
SPEEDUP = 4
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
START = (5.0, 5.0, 1.5)
OFFSET_NED_M = (3.0, 2.0, -2.0)
TOLERANCE_M = 0.3
REACH_WITHIN_SIM_S = 10.0

pytestmark = [pytest.mark.compat, pytest.mark.instances(INSTANCE)]


async def fly(port: int) -> tuple[float, float]:
    """(closest distance to the target within the time limit in m, simulated seconds it took)."""
    async with connected(port) as (drone, home):
        offboard, action, telemetry = OffboardAsync(drone), ActionAsync(drone), TelemetryAsync(drone)
        h = home.position
        target = (h.north_m + OFFSET_NED_M[0], h.east_m + OFFSET_NED_M[1], h.down_m + OFFSET_NED_M[2])
        await action.arm()
        await offboard.set_position_ned(PositionNedYaw(h.north_m, h.east_m, h.down_m, 0.0))
        await offboard.start()
        await offboard.set_position_ned(PositionNedYaw(*target, 0.0))
        loop = asyncio.get_running_loop()
        began = loop.time()
        closest = math.inf
        async with asyncio.timeout(REACH_WITHIN_SIM_S / SPEEDUP + 5.0):
            async for pv in telemetry.subscribe_position_velocity_ned():
                p = pv.position
                closest = min(closest, math.dist((p.north_m, p.east_m, p.down_m), target))
                speed = math.hypot(pv.velocity.north_m_s, pv.velocity.east_m_s, pv.velocity.down_m_s)
                if closest <= TOLERANCE_M and speed < 0.2 or loop.time() - began > REACH_WITHIN_SIM_S / SPEEDUP:
                    break
        took_sim_s = (loop.time() - began) * SPEEDUP
        await offboard.stop()
        await action.land()
        return closest, took_sim_s


def test_mavsdk_offboard_set_position_ned_reaches_the_target():
    with running_autopilot(INSTANCE, OPEN_MAP, START, speedup=SPEEDUP) as ap:
        closest, took_sim_s = asyncio.run(fly(ap.api_client_port))
    assert closest <= TOLERANCE_M and took_sim_s <= REACH_WITHIN_SIM_S, (closest, took_sim_s)
