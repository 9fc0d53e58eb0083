"""Upload and read back the mission over the flight's link, driving the pure transfer clients on the wall clock."""

import time

from gcs.flight.flight_link import FlightError, FlightLink
from gcs.link.connection import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from gcs.link.mission_transfer import MissionDownloader, MissionUploader, Target
from gcs.mission.items import MissionItem

TRANSFER_TIMEOUT_S = 60.0  # a bound on the whole transfer; the clients' own retries fail it much sooner


def _run(link: FlightLink, transfer: MissionUploader | MissionDownloader, what: str) -> None:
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


def upload_mission(link: FlightLink, items: list[MissionItem]) -> None:
    _run(link, MissionUploader(items, _target(link)), "mission upload")


def download_mission(link: FlightLink) -> list[MissionItem]:
    downloader = MissionDownloader(_target(link))
    _run(link, downloader, "mission download")
    return downloader.items
