"""Upload and read back the mission over the flight's link: the pure transfer clients on the vehicle's clock.

Each step waits 0.5 s of the vehicle's simulated time, as long as the vehicle waits for us in its
own terms, so a vehicle at 20x never gives up on a transfer the ground station still runs. A step
is retried for as long as the vehicle keeps the transfer open (RETRIES_WHILE_THE_VEHICLE_WAITS, not
MAVSDK's 5: those fail one 92-item download in 5 over LP(20, 25)). A transfer that went silent past
its retries starts over, as FlightLink.run_until_answered does every exchange.
"""

from gcs.flight.flight_link import FlightLink
from gcs.link.mission_transfer import RETRIES_WHILE_THE_VEHICLE_WAITS, MissionDownloader, MissionUploader
from sim.mavlink import MissionItem


def upload_mission(link: FlightLink, items: list[MissionItem]) -> None:
    link.drain()
    link.run_until_answered(lambda: MissionUploader(items, link.target, retries=RETRIES_WHILE_THE_VEHICLE_WAITS),
                            what="mission upload")


def download_mission(link: FlightLink) -> list[MissionItem]:
    link.drain()
    downloader = link.run_until_answered(
        lambda: MissionDownloader(link.target, retries=RETRIES_WHILE_THE_VEHICLE_WAITS), what="mission download")
    assert downloader is not None  # without took_effect, only a finished download returns
    return downloader.items
