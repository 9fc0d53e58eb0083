"""The steps MAVSDK-Python's examples share, with mavsdk-grpc (the classic `System()` API) against
`treehop-autopilot` with no --map: PX4 SITL's open field, the vehicle at PX4's default home.

    async with px4_drone(INSTANCE) as drone:          # connected, global position and home OK
        await step(drone.action.arm(), "arm")
        await takeoff(drone)
        ...
        await land(drone)

Every step is bounded by a wall-clock timeout, so a refused command fails the test at once with what
the vehicle said, where the example itself would wait forever. Waits are on what telemetry shows
(positions reached, modes seen), never on a sleep: the examples' `asyncio.sleep(10)` is simulated
seconds only at speed-up 1.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import AsyncIterator, Awaitable, Callable, Sequence
from typing import Any, TypeVar

import mavsdk_grpc as mavsdk
from mavsdk_grpc.telemetry import FlightMode

from sim.geodesy import DEFAULT_HOME, LocalProjection
from tests.autopilot_process import running_autopilot
from tests.udp_ports import GRPC_PORT_BASE

SPEEDUP = 20.0
OFFBOARD_SPEEDUP = 4.0
"""MAVSDK resends the offboard setpoint at 20 Hz of wall time. PX4 (and treehop) need a stream faster than
2 Hz of simulated time to enter OFFBOARD and a setpoint younger than COM_OF_LOSS_T (1 s) to stay in it: at a
speed-up of 4 that stream is 5 Hz of simulated time. Faster runs lose offboard, as PX4 SITL at that speed would."""
STEP_TIMEOUT_S = 20.0
TAKEOFF_ALT_M = 2.5
"""PX4's MIS_TAKEOFF_ALT default, which action.takeoff() climbs to."""
ALT_TOLERANCE_M = 0.5
HOME = LocalProjection(*DEFAULT_HOME)

T = TypeVar("T")


async def step(awaitable: Awaitable[T], what: str, timeout_s: float = STEP_TIMEOUT_S) -> T:
    """Await one call of the example; a timeout is a failure that names the step."""
    try:
        return await asyncio.wait_for(awaitable, timeout_s)
    except TimeoutError:
        raise AssertionError(f"{what}: no answer within {timeout_s} s wall time") from None


async def latest(stream: Callable[[], AsyncIterator[T]], what: str) -> T:
    """The next value of a telemetry stream (the examples' `async for ...: break`)."""
    return await until(stream, lambda _: True, what)


async def until(stream: Callable[[], AsyncIterator[T]], accept: Callable[[T], bool], what: str,
                timeout_s: float = STEP_TIMEOUT_S) -> T:
    """The first value of a telemetry stream that `accept` takes; a timeout names the last value seen."""
    last: list[Any] = [None]

    async def first() -> T:
        async for value in stream():
            last[0] = value
            if accept(value):
                return value
        raise AssertionError(f"{what}: the stream ended")

    try:
        return await asyncio.wait_for(first(), timeout_s)
    except TimeoutError:
        raise AssertionError(f"{what}: not within {timeout_s} s wall time; last value {last[0]}") from None


@contextlib.asynccontextmanager
async def px4_drone(instance: int, speedup: float = SPEEDUP,
                    extra_args: Sequence[str] = ()) -> AsyncIterator[mavsdk.System]:
    """The autopilot in the default world and a connected mavsdk-grpc System, as every example starts."""
    with running_autopilot(instance, None, None, speedup=speedup, extra_args=extra_args) as ap:
        drone = mavsdk.System(port=GRPC_PORT_BASE + instance)
        try:
            await step(drone.connect(system_address=f"udpin://0.0.0.0:{ap.api_client_port}"), "connect")
            await until(drone.core.connection_state, lambda s: s.is_connected, "connected")
            await until(drone.telemetry.health, lambda h: h.is_global_position_ok and h.is_home_position_ok,
                        "global position and home OK")
            yield drone
        finally:
            drone._stop_mavsdk_server()  # the example leaves it to the interpreter's exit


async def takeoff(drone: mavsdk.System, alt_m: float = TAKEOFF_ALT_M) -> None:
    """action.takeoff() from the ground: in air, at the takeoff height, then HOLD as PX4 does."""
    await step(drone.action.takeoff(), "takeoff")
    await until(drone.telemetry.position, lambda p: p.relative_altitude_m > alt_m - ALT_TOLERANCE_M,
                f"climbed to {alt_m} m", timeout_s=30.0)
    await until(drone.telemetry.flight_mode, lambda m: m == FlightMode.HOLD, "HOLD after takeoff")


async def land(drone: mavsdk.System, timeout_s: float = 60.0) -> None:
    """action.land(), then on the ground and disarmed (PX4 disarms COM_DISARM_LAND after touchdown)."""
    await step(drone.action.land(), "land")
    await landed(drone, timeout_s)


async def landed(drone: mavsdk.System, timeout_s: float = 60.0) -> None:
    await until(drone.telemetry.in_air, lambda v: not v, "landed", timeout_s=timeout_s)
    await until(drone.telemetry.armed, lambda v: not v, "disarmed after landing")


def north_east_of_home_m(lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """Where a geodetic point is, in metres north and east of PX4's default home."""
    north_m, east_m, _ = HOME.to_local(lat_deg, lon_deg, DEFAULT_HOME[2])
    return north_m, east_m


def horizontal_distance_m(position: Any, lat_deg: float, lon_deg: float) -> float:
    """Metres between a telemetry Position and a geodetic point."""
    a = north_east_of_home_m(position.latitude_deg, position.longitude_deg)
    b = north_east_of_home_m(lat_deg, lon_deg)
    return math.dist(a, b)


class Recorder:
    """Every value a telemetry stream gave while a flow ran (a background task collects them)."""

    def __init__(self, stream: Callable[[], AsyncIterator[Any]], changes_only: bool = False) -> None:
        self.values: list[Any] = []
        self._changes_only = changes_only
        self._task = asyncio.ensure_future(self._collect(stream))

    async def _collect(self, stream: Callable[[], AsyncIterator[Any]]) -> None:
        async for value in stream():
            if not (self._changes_only and self.values and self.values[-1] == value):
                self.values.append(value)

    async def close(self) -> list[Any]:
        self._task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await self._task
        return self.values


def run_flow(flow: Callable[[], Awaitable[T]], timeout_s: float = 180.0) -> T:
    """Run one example flow to its end, bounded as a whole."""
    async def bounded() -> T:
        return await step(flow(), "the whole flow", timeout_s)
    return asyncio.run(bounded())
