"""Ctrl-C during a flight: land the vehicle if it is flying, disarm it if it is on the ground, then exit."""

import contextlib
from collections.abc import Iterator

from pymavlink.dialects.v20 import common as mavlink

from gcs.flight.flight_link import FlightError, FlightLink
from gcs.flight.status_line import StatusLine

INTERRUPT_LANDING_TIMEOUT_S = 60.0


class FlightInterrupted(Exception):
    """The user stopped the flight; the vehicle was landed or disarmed first."""


@contextlib.contextmanager
def land_on_interrupt(link: FlightLink, status: StatusLine) -> Iterator[None]:
    try:
        yield
    except KeyboardInterrupt:
        status.event("interrupted: bringing the vehicle down")
        view = link.view
        try:
            if view.armed and view.landed_state != mavlink.MAV_LANDED_STATE_ON_GROUND:
                link.command(mavlink.MAV_CMD_NAV_LAND, what="landing")
                link.wait_until(lambda: view.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND,
                                INTERRUPT_LANDING_TIMEOUT_S, "the vehicle to land")
            if view.armed:
                link.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, what="disarming")
        except (FlightError, KeyboardInterrupt) as error:
            raise FlightInterrupted(f"interrupted; the vehicle may still be armed ({error})") from None
        raise FlightInterrupted("interrupted by the user; the vehicle landed and disarmed") from None
