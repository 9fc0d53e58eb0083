"""Upload and read back the mission over the flight's link: the pure transfer clients on the vehicle's clock.

Each step waits 0.5 s of the vehicle's simulated time, as long as the vehicle waits for us in its
own terms, so a vehicle at 20x never gives up on a transfer the ground station still runs. A
transfer that went silent past its retries (an item lost six times in a row: 0.2 % of the items
of a download over LP(20, 25)) starts over, as FlightLink.run_until_answered does every exchange.
"""

from gcs.flight.flight_link import FlightLink
from gcs.link.mission_transfer import MissionDownloader, MissionUploader
from sim.mavlink import MissionItem


def upload_mission(link: FlightLink, items: list[MissionItem]) -> None:
    link.drain()
    link.run_until_answered(lambda: MissionUploader(items, link.target), what="mission upload")


def download_mission(link: FlightLink) -> list[MissionItem]:
    link.drain()
    downloader = link.run_until_answered(lambda: MissionDownloader(link.target), what="mission download")
    assert downloader is not None  # without took_effect, only a finished download returns
    return downloader.items
