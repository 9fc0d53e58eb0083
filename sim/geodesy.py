"""WGS84 latitude/longitude <-> a local tangent plane (north, east, down) around a reference point.

The projection is azimuthal equidistant on a sphere of radius 6371 km, the same model as
PX4's `MapProjection` (lib/geo), so local positions computed here agree with what a PX4
vehicle would report for the same global position. Altitude is AMSL; down is
`ref_alt_m - alt_m`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

EARTH_RADIUS_M = 6371000.0
DEFAULT_HOME: tuple[float, float, float] = (47.397742, 8.545594, 488.0)
"""PX4 SITL's default home: latitude deg, longitude deg, altitude m AMSL."""

_TINY_ANGLE_RAD = 1e-12


@dataclass(frozen=True, slots=True)
class LocalProjection:
    """A tangent plane at (ref_lat_deg, ref_lon_deg, ref_alt_m); local axes are NED metres."""

    ref_lat_deg: float
    ref_lon_deg: float
    ref_alt_m: float
    _ref_lat_rad: float = field(init=False, repr=False)
    _ref_lon_rad: float = field(init=False, repr=False)
    _sin_ref_lat: float = field(init=False, repr=False)
    _cos_ref_lat: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        values = (self.ref_lat_deg, self.ref_lon_deg, self.ref_alt_m)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"reference point must be finite, got {values}")
        if not -90.0 <= self.ref_lat_deg <= 90.0:
            raise ValueError(f"reference latitude {self.ref_lat_deg} deg is outside [-90, 90]")
        lat_rad = math.radians(self.ref_lat_deg)
        object.__setattr__(self, "_ref_lat_rad", lat_rad)
        object.__setattr__(self, "_ref_lon_rad", math.radians(self.ref_lon_deg))
        object.__setattr__(self, "_sin_ref_lat", math.sin(lat_rad))
        object.__setattr__(self, "_cos_ref_lat", math.cos(lat_rad))

    def to_local(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        """(north_m, east_m, down_m) of a global position relative to the reference point."""
        lat_rad = math.radians(lat_deg)
        d_lon = math.radians(lon_deg) - self._ref_lon_rad
        sin_lat, cos_lat = math.sin(lat_rad), math.cos(lat_rad)
        cos_d_lon = math.cos(d_lon)
        cos_c = self._sin_ref_lat * sin_lat + self._cos_ref_lat * cos_lat * cos_d_lon
        c = math.acos(max(-1.0, min(1.0, cos_c)))
        # k = c / sin(c) scales the angular offset to arc length; it tends to 1 at the reference.
        k = 1.0 if abs(c) < _TINY_ANGLE_RAD else c / math.sin(c)
        north = k * (self._cos_ref_lat * sin_lat - self._sin_ref_lat * cos_lat * cos_d_lon) * EARTH_RADIUS_M
        east = k * cos_lat * math.sin(d_lon) * EARTH_RADIUS_M
        return (north, east, self.ref_alt_m - alt_m)

    def to_global(self, north_m: float, east_m: float, down_m: float) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_m) of a local NED position; longitude wrapped to [-180, 180)."""
        x_rad = north_m / EARTH_RADIUS_M
        y_rad = east_m / EARTH_RADIUS_M
        c = math.hypot(x_rad, y_rad)
        alt_m = self.ref_alt_m - down_m
        if c < _TINY_ANGLE_RAD:
            return (self.ref_lat_deg, self.ref_lon_deg, alt_m)
        sin_c, cos_c = math.sin(c), math.cos(c)
        sin_lat = cos_c * self._sin_ref_lat + x_rad * sin_c * self._cos_ref_lat / c
        lat_rad = math.asin(max(-1.0, min(1.0, sin_lat)))
        lon_rad = self._ref_lon_rad + math.atan2(
            y_rad * sin_c, c * self._cos_ref_lat * cos_c - x_rad * self._sin_ref_lat * sin_c
        )
        lon_deg = (math.degrees(lon_rad) + 180.0) % 360.0 - 180.0
        return (math.degrees(lat_rad), lon_deg, alt_m)


_PLACEMENT_ITERATIONS = 3
"""Each pass shrinks the error by about the offset over the Earth's radius: three reach micrometres at 1 km."""


def projection_placing(local_ned_m: tuple[float, float, float], at: tuple[float, float, float]) -> LocalProjection:
    """The projection whose local point `local_ned_m` (north, east, down m) is the global point `at` (lat, lon, alt).

    This places a map: put its start at a chosen home. The reference point is found by moving it
    until the local point projects onto `at` (a reversed offset alone misses by millimetres per
    hundred metres, because meridians converge). ValueError for a bad `at`, as LocalProjection.
    """
    north_m, east_m, down_m = local_ned_m
    lat_deg, lon_deg, alt_m = at
    ref_alt_m = alt_m + down_m
    target = LocalProjection(lat_deg, lon_deg, ref_alt_m)
    origin = LocalProjection(*target.to_global(-north_m, -east_m, 0.0)[:2], ref_alt_m)
    for _ in range(_PLACEMENT_ITERATIONS):
        got_n, got_e, _ = origin.to_local(lat_deg, lon_deg, ref_alt_m)
        origin = LocalProjection(*origin.to_global(got_n - north_m, got_e - east_m, 0.0)[:2], ref_alt_m)
    return origin
