"""Items that arrive after their upload ended: a lossy link's retransmissions, overtaken by the end.

Over LP(20, 25) the vehicle re-asks for an item after 250 ms, so a slow ground station answers
twice, and the jitter lets its second copy of item k arrive after item k+1: after the final
ACK when k+1 was the last item, or after the ground station's own cancel. Such an item is
ignored; an ERROR would reach the ground station in place of a lost ACCEPTED, or as the answer
to the transfer it starts next. The item that ended the upload, sent again because its ACK was
lost, gets that ACK again. An item outside any transfer is still an ERROR, as PX4's.
"""

import pytest
from pymavlink.dialects.v20 import common as mavlink

from tests.protocol.test_mission_server import OTHER, VEHICLE, Vehicle, acks, count, mission, stored_bytes, waypoint

pytestmark = pytest.mark.protocol


def test_an_earlier_item_after_the_final_ack_is_ignored_and_the_last_one_acked_again():
    v = Vehicle()
    items = mission(4)
    assert acks(v.upload(items)) == [mavlink.MAV_MISSION_ACCEPTED]
    revision = v.store.revision
    assert [v.send(items[seq]) for seq in (2, 0, 1)] == [[], [], []]
    assert acks(v.send(items[-1])) == [mavlink.MAV_MISSION_ACCEPTED]
    assert v.server.ignored == 3 and v.store.revision == revision and not v.server.busy


def test_a_cancel_from_the_uploader_leaves_the_mission_untouched_and_its_late_items_are_ignored():
    v = Vehicle()
    v.upload(mission(3))
    before = stored_bytes(v.store)
    v.send(count(5))
    v.send(waypoint(0))
    v.send(waypoint(1))
    assert v.send(mavlink.MAVLink_mission_ack_message(*VEHICLE, mavlink.MAV_MISSION_OPERATION_CANCELLED, 0)) == []
    assert v.send(waypoint(1)) == [] and v.send(waypoint(4)) == []  # the last seq too: it was never accepted
    assert stored_bytes(v.store) == before and not v.server.busy
    assert acks(v.upload(mission(2))) == [mavlink.MAV_MISSION_ACCEPTED]


def test_a_late_ack_of_a_download_leaves_the_upload_that_followed_it_running():
    """The ground station ends a download with ACK ACCEPTED and starts an upload at once; the jitter lets the
    ACK arrive after the upload's MISSION_COUNT. Only OPERATION_CANCELLED ends an upload, as PX4's."""
    v = Vehicle()
    v.upload(mission(2))
    v.send(mavlink.MAVLink_mission_request_list_message(*VEHICLE, 0))
    v.send(count(3))
    assert v.send(mavlink.MAVLink_mission_ack_message(*VEHICLE, mavlink.MAV_MISSION_ACCEPTED, 0)) == []
    assert v.server.busy and v.server.ignored == 1
    (request,) = v.send(waypoint(0))
    assert request.get_type() == "MISSION_REQUEST_INT" and request.seq == 1
    v.send(waypoint(1))
    assert acks(v.send(waypoint(2))) == [mavlink.MAV_MISSION_ACCEPTED] and v.store.count == 3


def test_a_refused_item_sent_again_gets_its_refusal_again_and_earlier_items_are_ignored():
    v = Vehicle()
    v.send(count(3))
    v.send(waypoint(0))
    assert acks(v.send(waypoint(1, command=31000))) == [mavlink.MAV_MISSION_UNSUPPORTED]
    assert acks(v.send(waypoint(1, command=31000))) == [mavlink.MAV_MISSION_UNSUPPORTED]  # its ACK was lost
    assert v.send(waypoint(0)) == [] and v.store.count == 0 and not v.server.busy


def test_after_the_timeout_an_item_is_an_error_again():
    v = Vehicle()
    v.send(count(3))
    v.send(waypoint(0))
    assert acks(v.advance(5_000_000)) == [mavlink.MAV_MISSION_OPERATION_CANCELLED]
    assert acks(v.send(waypoint(1))) == [mavlink.MAV_MISSION_ERROR]  # silent for 5 s: nothing was in flight


def test_an_item_outside_any_transfer_is_an_error():
    v = Vehicle()
    assert acks(v.send(waypoint(0))) == [mavlink.MAV_MISSION_ERROR]
    v.upload(mission(3))
    assert acks(v.send(waypoint(5))) == [mavlink.MAV_MISSION_ERROR]  # beyond the upload that ended
    assert acks(v.send(waypoint(1), OTHER)) == [mavlink.MAV_MISSION_ERROR]  # another system's
