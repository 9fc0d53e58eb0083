"""Ctrl-C during a flight: bring the vehicle over free ground, land it if it is flying, disarm it, then exit."""

import contextlib
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from gcs.flight.flight_link import FlightError, FlightLink
from gcs.flight.landing_spot import landing_spot
from gcs.flight.recorder import FlightRecord
from gcs.flight.status_line import StatusLine
from sim.geodesy import LocalProjection
from sim.mavlink import MavCmd, MavFrame, MavLandedState
from sim.vec3 import Vec3
from sim.world import World

INTERRUPT_LANDING_TIMEOUT_S = 60.0
SPOT_SPEED_MPS = 1.0  # slow, so the vehicle stops over the spot instead of overshooting it
SPOT_REACHED_M = 0.15
SPOT_SETTLED_MPS = 0.15


class FlightInterruptedError(Exception):
    """The user stopped the flight; the vehicle was landed or disarmed first."""


@dataclass(frozen=True, slots=True)
class InterruptLanding:
    """What the guard needs to choose where to come down: the world with the flight's margin, the planned
    trajectory (N, 3) ENU metres, and the geodetic position of the map's ENU origin."""

    world: World
    trajectory_enu_m: np.ndarray
    origin: LocalProjection


@contextlib.contextmanager
def land_on_interrupt(link: FlightLink, status: StatusLine, landing: InterruptLanding,
                      record: FlightRecord) -> Iterator[None]:
    try:
        yield
    except KeyboardInterrupt:
        status.event("interrupted: bringing the vehicle down")
        view = link.view
        record.interrupted_us = view.time_us
        try:
            if view.armed and view.landed_state != MavLandedState.ON_GROUND:
                if view.position is not None:
                    _move_over_free_ground(link, landing, status, view.position.pos_enu_m)
                link.command(MavCmd.NAV_LAND, what="landing")
                link.wait_until(lambda: view.landed_state == MavLandedState.ON_GROUND,
                                INTERRUPT_LANDING_TIMEOUT_S, "the vehicle to land")
            if view.armed:
                link.command(MavCmd.COMPONENT_ARM_DISARM, 0, what="disarming")
        except (FlightError, KeyboardInterrupt) as error:
            raise FlightInterruptedError(f"interrupted; the vehicle may still be armed ({error})") from None
        raise FlightInterruptedError("interrupted by the user; the vehicle landed and disarmed") from None


def _move_over_free_ground(link: FlightLink, landing: InterruptLanding, status: StatusLine, at_enu_m: Vec3) -> None:
    """Reposition to where a straight descent keeps the margin, and wait until the vehicle holds there.

    Even when that is where the vehicle already is, it goes back to it: a land command would descend
    from wherever braking ends, up to a stopping distance further on.
    """
    view = link.view
    spot = landing_spot(landing.world, np.array(at_enu_m), landing.trajectory_enu_m)
    if spot is None:
        status.event("no point nearby has a free descent: landing where the vehicle is")
        return
    east_m, north_m, up_m = (float(v) for v in spot)
    status.event(f"coming down from ({east_m:.2f}, {north_m:.2f}, {up_m:.2f}) m ENU, where the descent is free")
    lat_deg, lon_deg, alt_m = landing.origin.to_global(north_m, east_m, -up_m)
    link.command_int(MavCmd.DO_REPOSITION, MavFrame.GLOBAL, (SPOT_SPEED_MPS, 0.0, 0.0, math.nan),
                     lat_deg, lon_deg, alt_m, what="moving over free ground")

    def holding_over_spot() -> bool:
        position = view.position
        return (position is not None
                and float(np.linalg.norm(np.array(position.pos_enu_m) - spot)) <= SPOT_REACHED_M
                and float(np.linalg.norm(position.vel_enu_mps)) <= SPOT_SETTLED_MPS)

    link.wait_until(holding_over_spot, INTERRUPT_LANDING_TIMEOUT_S, "the vehicle to hold over free ground")
