"""Upload and read back the mission over the flight's link, driving the pure transfer clients on the wall clock."""

import time
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from gcs.flight.flight_link import FlightError, FlightLink
from gcs.link.connection import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from gcs.link.mission_transfer import MissionDownloader, MissionUploader, Target
from sim.mavlink import MissionItem

Transfer = MissionUploader | MissionDownloader
# A timeout on either side, not a refusal of the mission: None (ours), OPERATION_CANCELLED (the vehicle's),
# ERROR (an item that arrived after the vehicle had already given up).
RETRYABLE_RESULTS = (None, mavlink.MAV_MISSION_OPERATION_CANCELLED, mavlink.MAV_MISSION_ERROR)

TRANSFER_TIMEOUT_S = 30.0  # a bound on the whole transfer; the clients' own retries fail it much sooner
# A vehicle running at 20x gives up on a silent transfer after 5 s of its time, a quarter of a wall second:
# a busy ground station can miss that, and then starts the whole transfer again (the stored mission is
# untouched by a failed one, so a fresh try is always safe).
TRANSFER_ATTEMPTS = 3


def _run(link: FlightLink, transfer: Transfer, what: str) -> None:
    link.drain()
    deadline_s = time.monotonic() + TRANSFER_TIMEOUT_S
    while not transfer.done:
        if time.monotonic() > deadline_s:
            raise FlightError(f"{what}: no end after {TRANSFER_TIMEOUT_S:.0f} s")
        now_us = int(time.monotonic() * 1e6)
        for message in transfer.tick(now_us):
            link.connection.send(message)
        for inbound in link.pump(0.005):
            for message in transfer.on_message(inbound, int(time.monotonic() * 1e6)):
                link.connection.send(message)
    if not transfer.succeeded:
        raise FlightError(f"{what} failed: {transfer.error}")


def _target(link: FlightLink) -> Target:
    return Target(link.target_system, own_sysid=GCS_SYSTEM_ID, own_compid=GCS_COMPONENT_ID)


def _run_with_retries(link: FlightLink, make: Callable[[], Transfer], what: str) -> Transfer:
    attempt = 1
    while True:
        transfer = make()
        try:
            _run(link, transfer, what)
            return transfer
        except FlightError:
            if attempt == TRANSFER_ATTEMPTS or transfer.result not in RETRYABLE_RESULTS:
                raise
            attempt += 1


def upload_mission(link: FlightLink, items: list[MissionItem]) -> None:
    _run_with_retries(link, lambda: MissionUploader(items, _target(link)), "mission upload")


def download_mission(link: FlightLink) -> list[MissionItem]:
    return _run_with_retries(link, lambda: MissionDownloader(_target(link)), "mission download").items
