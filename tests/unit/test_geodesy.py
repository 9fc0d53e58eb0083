"""The local tangent-plane projection: round trips, known distances, the reference point itself."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.geodesy import DEFAULT_HOME, EARTH_RADIUS_M, LocalProjection

pytestmark = pytest.mark.unit

HOME = LocalProjection(*DEFAULT_HOME)
local_offsets = st.floats(-5000.0, 5000.0, allow_nan=False)


def test_reference_point_is_the_origin():
    assert HOME.to_local(*DEFAULT_HOME) == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert HOME.to_global(0.0, 0.0, 0.0) == DEFAULT_HOME


def test_one_arc_minute_north_is_its_arc_length():
    north, east, down = HOME.to_local(DEFAULT_HOME[0] + 1.0 / 60.0, DEFAULT_HOME[1], DEFAULT_HOME[2])
    assert north == pytest.approx(EARTH_RADIUS_M * math.radians(1.0 / 60.0), rel=1e-9)
    assert east == pytest.approx(0.0, abs=1e-6)
    assert down == 0.0


def test_east_shrinks_with_cos_latitude_and_down_is_negative_altitude():
    north, east, down = HOME.to_local(DEFAULT_HOME[0], DEFAULT_HOME[1] + 0.001, DEFAULT_HOME[2] + 10.0)
    expected_east = EARTH_RADIUS_M * math.radians(0.001) * math.cos(math.radians(DEFAULT_HOME[0]))
    assert east == pytest.approx(expected_east, rel=1e-6)
    assert north > 0.0  # a great circle bends poleward of the parallel
    assert down == pytest.approx(-10.0)


@settings(max_examples=60)
@given(local_offsets, local_offsets, st.floats(-100.0, 100.0))
def test_local_global_local_round_trip(north, east, down):
    assert HOME.to_local(*HOME.to_global(north, east, down)) == pytest.approx((north, east, down), abs=1e-6)


@settings(max_examples=60)
@given(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05))
def test_global_local_global_round_trip(d_lat, d_lon):
    lat, lon = DEFAULT_HOME[0] + d_lat, DEFAULT_HOME[1] + d_lon
    back = HOME.to_global(*HOME.to_local(lat, lon, 500.0))
    assert back == pytest.approx((lat, lon, 500.0), abs=1e-10)


def test_distance_from_reference_is_preserved():
    # Azimuthal equidistant: the distance to the reference is the great-circle distance.
    north, east, _ = HOME.to_local(48.0, 9.0, 0.0)
    lat1, lon1, lat2, lon2 = map(math.radians, (DEFAULT_HOME[0], DEFAULT_HOME[1], 48.0, 9.0))
    central = math.acos(math.sin(lat1) * math.sin(lat2) + math.cos(lat1) * math.cos(lat2) * math.cos(lon2 - lon1))
    assert math.hypot(north, east) == pytest.approx(EARTH_RADIUS_M * central, rel=1e-9)


def test_longitude_wraps_across_the_antimeridian():
    projection = LocalProjection(0.0, 179.9999, 0.0)
    _, lon, _ = projection.to_global(0.0, 100.0, 0.0)
    assert -180.0 <= lon < -179.99


@pytest.mark.parametrize("reference", [(91.0, 0.0, 0.0), (float("nan"), 0.0, 0.0), (0.0, 0.0, float("inf"))])
def test_bad_reference_point_is_refused(reference):
    with pytest.raises(ValueError, match="reference"):
        LocalProjection(*reference)
