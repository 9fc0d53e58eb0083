"""After the ground station lost the link (no heartbeat for HEARTBEAT_LOSS_S): wait for it, then tell what the
vehicle did meanwhile.

While the link is down no vehicle time reaches us, so the wait is on the wall clock. The ground
station keeps sending its heartbeat (the flight's tickers run), so a vehicle that hears it again
says "Data link regained"; its heartbeat's mode then shows what it did: held, returned or landed
per NAV_DLL_ACT once COM_DL_LOSS_T passed, or carried on. The report is a Failover (one line, and
summary.json's `failover`); the flight ends there, with the vehicle in its failsafe's hands.
"""

from gcs.flight.failover import Failover, FailoverWatch
from gcs.flight.flight_link import FlightLink

LINK_REGAIN_WAIT_S = 20.0
"""Wall seconds to wait for the link's return: longer than PX4's default COM_DL_LOSS_T (10 s) at real time."""
REGAINED_HEARTBEATS = 2
SETTLE_US = 2_000_000
"""Vehicle time to listen once the link is back: its mode in a heartbeat or two, its STATUSTEXTs."""


def after_link_loss(link: FlightLink, watch: FailoverWatch, wait_s: float = LINK_REGAIN_WAIT_S) -> Failover:
    view = link.view
    heard = view.heartbeats
    link.tickers.append(watch.observe)  # it looks at the vehicle's time after every read
    try:
        if not link.listen_until(lambda: view.heartbeats >= heard + REGAINED_HEARTBEATS, wait_s):
            return watch.report(link_lost=True, regained=False)
        settled_us = view.time_us + SETTLE_US
        link.listen_until(lambda: view.time_us >= settled_us, wait_s)
        return watch.report(link_lost=True)
    finally:
        link.tickers.remove(watch.observe)
