"""PX4 SITL's UDP port scheme for instance I (px4-rc.mavlink): one function from instance to ports."""

from dataclasses import dataclass

GCS_BIND_BASE = 18570
GCS_REMOTE_PORT = 14550
API_BIND_BASE = 14580
API_REMOTE_BASE = 14540
INSTANCE_MAX = 199
"""Instances 0..INSTANCE_MAX: system ids up to 200, clear of MAVSDK's 245 and the ground station's 255."""


@dataclass(frozen=True, slots=True)
class Px4Ports:
    """The GCS link binds `gcs_bind` and sends to `gcs_remote` (QGC); the API link binds `api_bind` and
    sends to `api_remote` (MAVSDK's default `udpin://:14540` for instance 0)."""

    gcs_bind: int
    gcs_remote: int
    api_bind: int
    api_remote: int


def px4_ports(instance: int) -> Px4Ports:
    return Px4Ports(GCS_BIND_BASE + instance, GCS_REMOTE_PORT, API_BIND_BASE + instance, API_REMOTE_BASE + instance)
