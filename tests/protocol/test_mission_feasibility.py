"""PX4's mission feasibility check at upload (in-process vehicle, fake clock): a mission with an item outside the
geofence (GF_MAX_HOR_DIST / GF_MAX_VER_DIST from home, the uploaded fence) is refused when its last item arrives,
with MAV_MISSION_ERROR and a CRITICAL STATUSTEXT naming the item and the limit; the stored mission stays."""

import re

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.assembly import wire_mission_checks
from tests.protocol.test_geofence_and_prearm import fence_items
from tests.protocol.test_mission_vehicle import SYSID, Wired, local

pytestmark = pytest.mark.protocol

M = mavlink
INSIDE = [local(0, M.MAV_CMD_NAV_TAKEOFF, d=-3.0), local(1, M.MAV_CMD_NAV_WAYPOINT, n=4.0, d=-3.0)]


def wired():
    w = Wired()
    wire_mission_checks(w.vehicle, w.vehicle._mission)
    w.upload(INSIDE)
    return w


def refused_upload(w, items):
    """Upload `items`; the final MISSION_ACK's result and the STATUSTEXT sent with it (chunks joined)."""
    replies = w.send(M.MAVLink_mission_count_message(SYSID, 1, len(items), 0))
    for item in items:
        assert [m.seq for m in replies if m.get_type() == "MISSION_REQUEST_INT"] == [item.seq]
        replies = w.send(item)
    (ack,) = [m for m in replies if m.get_type() == "MISSION_ACK"]
    status = [m for m in replies if m.get_type() == "STATUSTEXT"]
    assert {m.severity for m in status} == {M.MAV_SEVERITY_CRITICAL}
    return ack.type, "".join(m.text for m in status)


def stored(w):
    return [(item.seq, item.x) for item in w.vehicle._mission.store.mission.items]


@pytest.mark.parametrize(("limit", "far", "text"), [
    ("GF_MAX_HOR_DIST", local(2, M.MAV_CMD_NAV_WAYPOINT, n=25.0, d=-3.0),
     r"Mission rejected: Mission item 2 outside geofence: 5\.0 m beyond GF_MAX_HOR_DIST \(20 m from home\)"),
    ("GF_MAX_VER_DIST", local(2, M.MAV_CMD_NAV_WAYPOINT, n=4.0, d=-30.0),
     # home is the ground under the vehicle, a few centimetres below the map origin the item counts from
     r"Mission rejected: Mission item 2 outside geofence: 9\.\d m above GF_MAX_VER_DIST \(20 m above home\)"),
])
def test_an_item_beyond_a_distance_limit_refuses_the_upload_and_keeps_the_old_mission(limit, far, text):
    w = wired()
    before = stored(w)
    w.vehicle.store.set(limit, 20.0)
    result, said = refused_upload(w, [*INSIDE, far])
    assert result == M.MAV_MISSION_ERROR
    assert re.fullmatch(text, said)
    assert stored(w) == before
    w.vehicle.store.set(limit, 0.0)
    w.upload([*INSIDE, far])
    assert len(stored(w)) == 3


def test_an_item_in_an_exclusion_zone_of_the_uploaded_fence_refuses_the_upload():
    w = wired()
    before = stored(w)
    fence_items(w.vehicle, [("circle", False, (10.0, 0.0), 3.0)])
    result, said = refused_upload(w, [*INSIDE, local(2, M.MAV_CMD_NAV_WAYPOINT, n=10.0, e=1.0, d=-3.0)])
    assert result == M.MAV_MISSION_ERROR
    assert said == "Mission rejected: Mission item 2 outside geofence: inside an exclusion zone of the uploaded fence"
    assert stored(w) == before
    result, _ = refused_upload(w, [local(0, M.MAV_CMD_NAV_WAYPOINT, n=10.0, d=-3.0)])
    assert result == M.MAV_MISSION_ERROR and stored(w) == before
