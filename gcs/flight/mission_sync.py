"""Upload and read back the mission over the flight's link: the pure transfer clients on the vehicle's clock.

Each step waits 0.5 s of the vehicle's simulated time, as long as the vehicle waits for us in its
own terms, so a vehicle at 20x never gives up on a transfer the ground station still runs.
"""

from gcs.flight.flight_link import FlightLink
from gcs.link.mission_transfer import MissionDownloader, MissionUploader
from sim.mavlink import MissionItem


def upload_mission(link: FlightLink, items: list[MissionItem]) -> None:
    link.drain()
    link.run(MissionUploader(items, link.target), "mission upload")


def download_mission(link: FlightLink) -> list[MissionItem]:
    link.drain()
    downloader = MissionDownloader(link.target)
    link.run(downloader, "mission download")
    return downloader.items
