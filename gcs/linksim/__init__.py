"""treehop-link: a seeded lossy UDP relay between two MAVLink peers (a pure decision core and a thin socket loop)."""

from gcs.linksim.core import Delivery, Direction, DirectionCounts, Impairment, LinkCore, lossy
from gcs.linksim.relay import LinkOptions, LinkStatus, Relay, run_link

__all__ = ["Delivery", "Direction", "DirectionCounts", "Impairment", "LinkCore", "LinkOptions", "LinkStatus", "Relay",
           "lossy", "run_link"]
