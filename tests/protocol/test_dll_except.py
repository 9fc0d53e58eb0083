"""COM_DLL_EXCEPT on the in-process vehicle (fake clock): a data link lost in an excepted mode (here Hold, AUTO.LOITER)
triggers nothing; the same loss fails safe at once when the exception is taken away."""

import pytest

from sim.mavlink import FlightMode
from tests.autopilot_process import in_process_vehicle
from tests.protocol.test_commander import Clock, arm_and_take_off, fly, gcs_heartbeat, texts

pytestmark = pytest.mark.protocol

HOLD_BIT = 2


def test_a_link_lost_in_an_excepted_hold_is_ignored_until_the_exception_is_cleared():
    vehicle, clock = in_process_vehicle(), Clock()
    for name, value in (("NAV_DLL_ACT", 3), ("COM_DL_LOSS_T", 5.0), ("COM_FAIL_ACT_T", 0.0),
                        ("COM_DLL_EXCEPT", HOLD_BIT)):
        vehicle.store.set(name, value)
    vehicle.handle(0, gcs_heartbeat(), clock.now_us)  # NAV_DLL_ACT set: arming needs a GCS link
    arm_and_take_off(vehicle, clock)
    fly(vehicle, clock, 8.0)
    assert vehicle.commander.link_lost and vehicle.commander.mode is FlightMode.LOITER
    assert not any(text.startswith("Failsafe activated") for text in texts(vehicle))
    vehicle.store.set("COM_DLL_EXCEPT", 0)
    assert fly(vehicle, clock, 0.1, until=lambda v: v.commander.mode is FlightMode.LAND)
    assert "Failsafe activated: data link lost (Land)" in texts(vehicle)
