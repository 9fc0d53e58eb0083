"""Where the real autopilot puts its world on the globe: with no --map, PX4 SITL's field centred on PX4's
default home; with a map, the map's start at --home (default PX4's); with --origin, the map's ENU origin there."""

import pytest

from sim.geodesy import DEFAULT_HOME, LocalProjection
from tests.autopilot_process import ORIGIN_AT_DEFAULT_HOME, mavlink_client, running_autopilot, send_command
from tests.conftest import SHIPPED_MAPS_DIR

pytestmark = pytest.mark.sitl

OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"   # '# start 5 5 1.5' over the floor at z = 0
MAV_CMD_REQUEST_MESSAGE, HOME_POSITION_ID = 512, 242
VEHICLE_HALF_HEIGHT_M = 0.25   # the default (tello) preset's box: home is the resting box's centre


def home_position(ap):
    mav = mavlink_client(ap)
    try:
        assert mav.wait_heartbeat(timeout=5) is not None   # udpin: learn where the autopilot is
        _, seen = send_command(mav, ap.system_id, MAV_CMD_REQUEST_MESSAGE, HOME_POSITION_ID)
        for msg in seen:
            if msg.get_type() == "HOME_POSITION":
                return msg
        return mav.recv_match(type="HOME_POSITION", blocking=True, timeout=5)
    finally:
        mav.close()


@pytest.mark.instances(95)
def test_without_a_map_the_vehicle_is_at_px4s_default_home_at_the_field_centre():
    with running_autopilot(95, None, None, speedup=5) as ap:
        home = home_position(ap)
    assert (home.latitude, home.longitude) == (round(DEFAULT_HOME[0] * 1e7), round(DEFAULT_HOME[1] * 1e7))
    assert home.altitude == round((DEFAULT_HOME[2] + VEHICLE_HALF_HEIGHT_M) * 1e3)
    assert (home.x, home.y) == (0.0, 0.0)


@pytest.mark.instances(96)
def test_a_maps_start_is_placed_at_home_by_default_and_anywhere_with_home():
    with running_autopilot(96, OPEN_MAP, None, speedup=5) as ap:
        home = home_position(ap)
    assert (home.latitude, home.longitude) == (round(DEFAULT_HOME[0] * 1e7), round(DEFAULT_HOME[1] * 1e7))
    assert (home.x, home.y) == pytest.approx((5.0, 5.0))   # local NED stays about the map's origin
    with running_autopilot(96, OPEN_MAP, None, speedup=5, extra_args=("--home=-33.8568,151.2153,10",)) as ap:
        home = home_position(ap)
    assert (home.latitude, home.longitude) == (-338568000, 1512153000) and home.altitude == 10250


@pytest.mark.instances(97)
def test_origin_puts_the_maps_enu_origin_at_a_geodetic_point():
    with running_autopilot(97, OPEN_MAP, None, speedup=5, extra_args=ORIGIN_AT_DEFAULT_HOME) as ap:
        home = home_position(ap)
    north_m, east_m, _ = LocalProjection(*DEFAULT_HOME).to_local(home.latitude / 1e7, home.longitude / 1e7, 0.0)
    assert (north_m, east_m) == pytest.approx((5.0, 5.0), abs=0.02)
