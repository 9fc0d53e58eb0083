"""MissionServer rules, one test each: messages go through real MAVLink 2 encoding, time is a fake clock."""

import math
import struct

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.geometry import MissionFrames, NedBox
from autopilot.mission.protocol import MissionServer
from autopilot.mission.store import MissionStore
from autopilot.mission.validation import ItemValidator
from sim.geodesy import DEFAULT_HOME, LocalProjection
from sim.mavlink import MavCmd, MavFrame

pytestmark = pytest.mark.protocol

GCS, OTHER = (245, 190), (255, 230)
VEHICLE = (1, 1)
LAT0, LON0 = int(DEFAULT_HOME[0] * 1e7), int(DEFAULT_HOME[1] * 1e7)
NAN = math.nan


def wire(msg, src=GCS):
    """msg as the other side decodes it after MAVLink 2 encoding by a sender with ids `src`."""
    sender = mavlink.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    return mavlink.MAVLink(None).decode(bytearray(msg.pack(sender)))


def map_frames() -> MissionFrames:
    """The default home as map origin and home, and a 120 x 120 x 40 m map around it."""
    return MissionFrames(
        LocalProjection(*DEFAULT_HOME), DEFAULT_HOME[2], NedBox((-60.0, -60.0, -40.0), (60.0, 60.0, 0.0))
    )


class Vehicle:
    """A MissionServer with its store, and helpers that speak to it as a GCS would."""

    def __init__(self, **server_args) -> None:
        self.store = MissionStore()
        self.server = MissionServer(self.store, ItemValidator(map_frames()), *VEHICLE, **server_args)
        self.now_us = 0

    def send(self, msg, src=GCS) -> list:
        return [wire(reply, VEHICLE) for reply in self.server.on_message(wire(msg, src), self.now_us)]

    def advance(self, dt_us: int) -> list:
        self.now_us += dt_us
        return [wire(reply, VEHICLE) for reply in self.server.tick(self.now_us)]

    def upload(self, items, src=GCS) -> list:
        """The whole handshake; returns the final replies."""
        replies = self.send(count(len(items)), src)
        for it in items:
            assert [m.get_type() for m in replies] == ["MISSION_REQUEST_INT"] and replies[0].seq == it.seq
            replies = self.send(it, src)
        return replies


def count(n, mission_type=0, dst=VEHICLE):
    return mavlink.MAVLink_mission_count_message(*dst, n, mission_type)


def waypoint(seq, north_m=0.0, east_m=0.0, up_m=5.0, command=16, frame=MavFrame.GLOBAL_RELATIVE_ALT_INT,
             params=(0.0, 1.0, 0.0, NAN), x=None, y=None, z=None, dst=VEHICLE):
    """A MISSION_ITEM_INT north_m/east_m from the map origin (about 1.1e-5 deg of latitude per metre)."""
    x = LAT0 + round(north_m / 111195.0 * 1e7) if x is None else x
    y = LON0 + round(east_m / (111195.0 * math.cos(math.radians(DEFAULT_HOME[0]))) * 1e7) if y is None else y
    return mavlink.MAVLink_mission_item_int_message(
        *dst, seq, frame, command, int(seq == 0), 1, *params, x, y, up_m if z is None else z, 0,
    )


def mission(n):
    return [waypoint(i, north_m=0.05 * (i % 1000), up_m=2.0 + 0.001 * i) for i in range(n)]


def acks(replies) -> list[int]:
    return [m.type for m in replies if m.get_type() == "MISSION_ACK"]


def stored_bytes(store: MissionStore) -> list[bytes]:
    return [item.packed() for item in store.mission.items]


def test_upload_requests_each_item_and_acks_after_the_last():
    v = Vehicle()
    items = mission(5)
    assert acks(v.upload(items)) == [mavlink.MAV_MISSION_ACCEPTED]
    assert [item.seq for item in v.store.mission.items] == [0, 1, 2, 3, 4]
    assert not v.server.busy


def test_download_returns_what_was_stored_bit_for_bit():
    v = Vehicle()
    items = mission(3)
    items[1] = waypoint(1, params=(NAN, 0.3, -0.0, 123.456), z=3.0000001)
    items.append(mavlink.MAVLink_mission_item_int_message(*VEHICLE, 3, 2, 178, 0, 1, 1.0, 2.7, -1.0, 0.0, 0, 0, NAN, 0))
    v.upload(items)
    replies = v.send(mavlink.MAVLink_mission_request_list_message(*VEHICLE, 0))
    assert replies[0].get_type() == "MISSION_COUNT" and replies[0].count == 4
    for it in items:
        (got,) = v.send(mavlink.MAVLink_mission_request_int_message(*VEHICLE, it.seq, 0))
        assert got.get_type() == "MISSION_ITEM_INT" and got.target_system == GCS[0] and got.target_component == GCS[1]
        fields = ("seq", "frame", "command", "current", "autocontinue", "x", "y", "mission_type")
        assert [getattr(got, f) for f in fields] == [getattr(it, f) for f in fields]
        floats = ("param1", "param2", "param3", "param4", "z")
        assert [struct.pack("<f", getattr(got, f)) for f in floats] == [
            struct.pack("<f", getattr(it, f)) for f in floats
        ]
    assert v.send(mavlink.MAVLink_mission_ack_message(*VEHICLE, 0, 0)) == [] and not v.server.busy


def test_legacy_mission_item_upload_is_served_in_kind_and_stored_scaled():
    v = Vehicle()
    replies = v.send(count(1))
    assert replies[0].get_type() == "MISSION_REQUEST_INT"
    legacy = mavlink.MAVLink_mission_item_message(*VEHICLE, 0, 1, 16, 1, 1, 0.0, 0.0, 0.0, NAN, 3.25, -1.5, -2.0, 0)
    assert acks(v.send(legacy)) == [mavlink.MAV_MISSION_ACCEPTED]
    (stored,) = v.store.mission.items
    assert (stored.frame, stored.x, stored.y, stored.z) == (MavFrame.LOCAL_NED, 32500, -15000, -2.0)


def test_legacy_mission_request_is_answered_with_mission_item():
    v = Vehicle()
    v.upload(mission(2))
    v.send(mavlink.MAVLink_mission_request_list_message(*VEHICLE, 0))
    (got,) = v.send(mavlink.MAVLink_mission_request_message(*VEHICLE, 1, 0))
    assert got.get_type() == "MISSION_ITEM" and got.seq == 1
    assert got.x == pytest.approx(v.store.mission.items[1].x / 1e7, abs=1e-5)


def test_count_zero_clears_the_mission():
    v = Vehicle()
    v.upload(mission(3))
    assert acks(v.send(count(0))) == [mavlink.MAV_MISSION_ACCEPTED]
    assert v.store.count == 0


def test_clear_all_clears_and_acks():
    v = Vehicle()
    v.upload(mission(3))
    assert acks(v.send(mavlink.MAVLink_mission_clear_all_message(*VEHICLE, 0))) == [mavlink.MAV_MISSION_ACCEPTED]
    assert v.store.count == 0 and v.store.mission.opaque_id == 0


def test_set_current_moves_the_current_item_and_a_bad_seq_gets_statustext():
    v = Vehicle()
    v.upload(mission(4))
    revision = v.store.revision
    assert v.send(mavlink.MAVLink_mission_set_current_message(*VEHICLE, 2)) == []
    assert v.store.current_seq == 2 and v.store.revision == revision + 1
    (status,) = v.send(mavlink.MAVLink_mission_set_current_message(*VEHICLE, 9))
    assert status.get_type() == "STATUSTEXT" and "9" in status.text
    assert v.store.current_seq == 2


def test_do_set_mission_current_command_accepts_a_seq_and_denies_one_out_of_range():
    v = Vehicle()
    v.upload(mission(4))
    assert v.server.set_current_command(3.0) == mavlink.MAV_RESULT_ACCEPTED and v.store.current_seq == 3
    assert v.server.set_current_command(-1.0) == mavlink.MAV_RESULT_ACCEPTED and v.store.current_seq == 3
    assert v.server.set_current_command(4.0) == mavlink.MAV_RESULT_DENIED and v.store.current_seq == 3


def fence_item(seq, command=MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, param1=4.0, north=0, east=0,
               mission_type=mavlink.MAV_MISSION_TYPE_FENCE):
    """One fence (or rally) item as QGC uploads it: global frame, degrees * 1e7, param1 the vertex count or radius."""
    return mavlink.MAVLink_mission_item_int_message(*VEHICLE, seq, MavFrame.GLOBAL, command, 0, 1, param1, 0.0, 0.0,
                                                    0.0, LAT0 + north, LON0 + east, 0.0, mission_type)


def square(first_seq=0, inclusion=True):
    command = MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION if inclusion else MavCmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    corners = ((-1000, -1000), (1000, -1000), (1000, 1000), (-1000, 1000))
    return [fence_item(first_seq + i, command, 4.0, n, e) for i, (n, e) in enumerate(corners)]


def upload_typed(v, items, mission_type):
    replies = v.send(count(len(items), mission_type))
    for it in items:
        expected = [("MISSION_REQUEST_INT", it.seq, mission_type)]
        assert [(m.get_type(), m.seq, m.mission_type) for m in replies] == expected
        replies = v.send(it)
    return replies


def test_a_fence_upload_is_stored_typed_downloaded_and_cleared():
    v = Vehicle()
    v.upload(mission(2))
    items = square() + square(4, inclusion=False) + [fence_item(8, MavCmd.NAV_FENCE_CIRCLE_EXCLUSION, 15.0, 300, 300)]
    (ack,) = upload_typed(v, items, mavlink.MAV_MISSION_TYPE_FENCE)
    assert (ack.type, ack.mission_type) == (mavlink.MAV_MISSION_ACCEPTED, mavlink.MAV_MISSION_TYPE_FENCE)
    fence = v.server.fence.fence
    assert [(p.inclusion, len(p.vertices)) for p in fence.polygons] == [(True, 4), (False, 4)]
    assert fence.polygons[0].vertices[1].lat_deg == pytest.approx(DEFAULT_HOME[0] + 1e-4, abs=1e-7)
    assert [(c.inclusion, c.radius_m) for c in fence.circles] == [(False, 15.0)]
    assert v.store.count == 2  # the mission is untouched
    (reply,) = v.send(mavlink.MAVLink_mission_request_list_message(*VEHICLE, mavlink.MAV_MISSION_TYPE_FENCE))
    assert (reply.get_type(), reply.count) == ("MISSION_COUNT", 9)
    got = [v.send(mavlink.MAVLink_mission_request_int_message(*VEHICLE, i, mavlink.MAV_MISSION_TYPE_FENCE))[0]
           for i in range(9)]
    fields = ("command", "x", "y", "mission_type")
    assert [[getattr(g, f) for f in fields] for g in got] == [[getattr(i, f) for f in fields] for i in items]
    (reply,) = v.send(mavlink.MAVLink_mission_clear_all_message(*VEHICLE, mavlink.MAV_MISSION_TYPE_FENCE))
    assert reply.type == mavlink.MAV_MISSION_ACCEPTED and v.server.fence.fence.polygons == ()
    assert v.store.count == 2 and not v.server.busy


def test_a_polygon_of_two_vertices_is_refused_with_px4s_error_and_leaves_the_fence():
    v = Vehicle()
    upload_typed(v, square(), mavlink.MAV_MISSION_TYPE_FENCE)
    v.send(count(2, mavlink.MAV_MISSION_TYPE_FENCE))
    ack, status = v.send(fence_item(0, param1=2.0))
    assert (ack.type, ack.mission_type) == (mavlink.MAV_MISSION_ERROR, mavlink.MAV_MISSION_TYPE_FENCE)
    assert status.get_type() == "STATUSTEXT" and "too few vertices" in status.text
    assert len(v.server.fence.fence.polygons) == 1 and not v.server.busy


def test_a_polygon_missing_vertices_is_refused_whole():
    v = Vehicle()
    items = square()[:3] + [fence_item(3, MavCmd.NAV_FENCE_CIRCLE_INCLUSION, 10.0)]
    ack, status = upload_typed(v, items, mavlink.MAV_MISSION_TYPE_FENCE)
    assert ack.type == mavlink.MAV_MISSION_ERROR and "needs 4 vertices" in status.text
    assert v.server.fence.items == ()


def test_a_mission_item_in_a_fence_upload_is_unsupported():
    v = Vehicle()
    v.send(count(1, mavlink.MAV_MISSION_TYPE_FENCE))
    ack, status = v.send(fence_item(0, command=MavCmd.NAV_WAYPOINT))
    assert ack.type == mavlink.MAV_MISSION_UNSUPPORTED and "not a fence item" in status.text


def test_rally_points_are_stored_and_clear_all_clears_every_type():
    v = Vehicle()
    v.upload(mission(2))
    upload_typed(v, square(), mavlink.MAV_MISSION_TYPE_FENCE)
    rally = [fence_item(i, MavCmd.NAV_RALLY_POINT, 0.0, 500 * i, 0, mavlink.MAV_MISSION_TYPE_RALLY) for i in range(2)]
    (ack,) = upload_typed(v, rally, mavlink.MAV_MISSION_TYPE_RALLY)
    assert (ack.type, ack.mission_type) == (mavlink.MAV_MISSION_ACCEPTED, mavlink.MAV_MISSION_TYPE_RALLY)
    assert [p.lat_deg for p in v.server.rally.points] == pytest.approx([DEFAULT_HOME[0], DEFAULT_HOME[0] + 5e-5])
    (reply,) = v.send(mavlink.MAVLink_mission_clear_all_message(*VEHICLE, mavlink.MAV_MISSION_TYPE_ALL))
    assert reply.type == mavlink.MAV_MISSION_ACCEPTED
    assert (v.store.count, v.server.fence.items, v.server.rally.points) == (0, (), ())


def test_a_rally_upload_over_capacity_is_no_space():
    v = Vehicle()
    (reply,) = v.send(count(9, mavlink.MAV_MISSION_TYPE_RALLY))
    assert (reply.type, reply.mission_type) == (mavlink.MAV_MISSION_NO_SPACE, mavlink.MAV_MISSION_TYPE_RALLY)


def test_an_invalid_item_ends_the_upload_and_leaves_the_flying_mission_untouched():
    v = Vehicle()
    v.upload(mission(3))
    before = (stored_bytes(v.store), v.store.mission.opaque_id, v.store.revision)
    v.send(count(3))
    v.send(waypoint(0))
    assert acks(v.send(waypoint(1, command=31000))) == [mavlink.MAV_MISSION_UNSUPPORTED]
    assert (stored_bytes(v.store), v.store.mission.opaque_id, v.store.revision) == before and not v.server.busy


def test_the_expected_item_is_re_requested_every_250_ms():
    v = Vehicle()
    v.send(count(3))
    v.send(waypoint(0))
    assert v.advance(249_000) == []
    (again,) = v.advance(1_000)
    assert again.get_type() == "MISSION_REQUEST_INT" and again.seq == 1
    assert v.advance(200_000) == [] and v.advance(50_000)[0].seq == 1


def test_five_seconds_of_silence_cancels_the_upload_and_keeps_the_old_mission():
    v = Vehicle()
    v.upload(mission(2))
    before = stored_bytes(v.store)
    v.send(count(4))
    v.send(waypoint(0))
    replies = []
    for _ in range(20):
        replies += v.advance(250_000)
    kinds = [m.get_type() for m in replies]
    assert kinds.count("MISSION_REQUEST_INT") == 19 and kinds[-2:] == ["MISSION_ACK", "STATUSTEXT"]
    assert replies[-2].type == mavlink.MAV_MISSION_OPERATION_CANCELLED
    assert stored_bytes(v.store) == before and not v.server.busy
    assert acks(v.upload(mission(1))) == [mavlink.MAV_MISSION_ACCEPTED]


def test_out_of_sequence_items_are_dropped_and_the_expected_one_re_requested():
    v = Vehicle()
    v.send(count(3))
    v.send(waypoint(0))
    assert v.send(waypoint(2)) == [] and v.send(waypoint(0)) == []
    assert v.server.ignored == 2
    (again,) = v.advance(250_000)
    assert again.seq == 1
    assert [m.seq for m in v.send(waypoint(1))] == [2]


def test_a_flood_of_one_item_neither_grows_the_transfer_nor_keeps_it_alive():
    v = Vehicle()
    v.send(count(3))
    v.send(waypoint(0))
    for _ in range(10_000):
        v.server.on_message(wire(waypoint(0)), v.now_us)
        v.now_us += 500
    assert v.server.ignored == 10_000
    replies = v.advance(0)
    assert acks(replies) == [mavlink.MAV_MISSION_OPERATION_CANCELLED] and v.store.count == 0


def test_the_last_item_sent_again_after_the_ack_gets_the_ack_again():
    v = Vehicle()
    items = mission(3)
    v.upload(items)
    revision = v.store.revision
    assert acks(v.send(items[-1])) == [mavlink.MAV_MISSION_ACCEPTED]
    assert v.store.revision == revision
    assert v.send(items[1]) == [] and v.server.ignored == 1  # a late retransmission (test_mission_late_items.py)


def test_a_count_from_another_sender_mid_transfer_is_denied_and_the_transfer_completes():
    v = Vehicle()
    items = mission(3)
    v.send(count(3))
    v.send(items[0])
    (reply,) = v.send(count(7), OTHER)
    assert reply.type == mavlink.MAV_MISSION_DENIED and (reply.target_system, reply.target_component) == OTHER
    assert acks(v.send(waypoint(1), OTHER)) == [mavlink.MAV_MISSION_DENIED]
    assert [m.seq for m in v.send(items[1])] == [2]
    assert acks(v.send(items[2])) == [mavlink.MAV_MISSION_ACCEPTED] and v.store.count == 3


def test_a_download_request_during_an_upload_is_denied():
    v = Vehicle()
    v.send(count(3))
    assert acks(v.send(mavlink.MAVLink_mission_request_list_message(*VEHICLE, 0), OTHER)) == [
        mavlink.MAV_MISSION_DENIED
    ]
    assert acks(v.send(mavlink.MAVLink_mission_request_list_message(*VEHICLE, 0))) == [mavlink.MAV_MISSION_DENIED]
    assert v.server.busy


def test_the_same_sender_counting_again_restarts_its_upload():
    v = Vehicle()
    v.send(count(3))
    v.send(waypoint(0))
    v.send(waypoint(1))
    (reply,) = v.send(count(2))
    assert reply.get_type() == "MISSION_REQUEST_INT" and reply.seq == 0
    assert acks(v.upload(mission(2))) == [mavlink.MAV_MISSION_ACCEPTED] and v.store.count == 2


OUTSIDE = 61.0


@pytest.mark.parametrize("item, result", [
    (waypoint(0, command=31000), mavlink.MAV_MISSION_UNSUPPORTED),
    (waypoint(0, command=5001), mavlink.MAV_MISSION_ERROR),
    (waypoint(0, frame=mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT), mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
    (waypoint(0, frame=mavlink.MAV_FRAME_LOCAL_ENU), mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
    (waypoint(0, x=91 * 10**7), mavlink.MAV_MISSION_INVALID_PARAM5_X),
    (waypoint(0, y=-181 * 10**7), mavlink.MAV_MISSION_INVALID_PARAM6_Y),
    (waypoint(0, z=NAN), mavlink.MAV_MISSION_INVALID_PARAM7),
    (waypoint(0, north_m=OUTSIDE), mavlink.MAV_MISSION_INVALID_PARAM5_X),
    (waypoint(0, east_m=-OUTSIDE), mavlink.MAV_MISSION_INVALID_PARAM6_Y),
    (waypoint(0, up_m=41.0), mavlink.MAV_MISSION_INVALID_PARAM7),
    (waypoint(0, up_m=-1.0), mavlink.MAV_MISSION_INVALID_PARAM7),
    (waypoint(0, frame=MavFrame.LOCAL_NED, x=int(OUTSIDE * 1e4), y=0, z=-2.0), mavlink.MAV_MISSION_INVALID_PARAM5_X),
    (waypoint(0, params=(-1.0, 1.0, 0.0, NAN)), mavlink.MAV_MISSION_INVALID_PARAM1),
    (waypoint(0, params=(0.0, -2.0, 0.0, NAN)), mavlink.MAV_MISSION_INVALID_PARAM2),
    (waypoint(0, command=178, frame=2, params=(1.0, 0.0, -1.0, 0.0), x=0, y=0), mavlink.MAV_MISSION_INVALID_PARAM2),
    (waypoint(0, command=93, frame=2, params=(-1.0, 10.0, 0.0, 0.0), x=0, y=0), mavlink.MAV_MISSION_INVALID_PARAM1),
    (waypoint(0, params=(NAN, NAN, NAN, NAN)), mavlink.MAV_MISSION_ACCEPTED),
    (waypoint(0, command=mavlink.MAV_CMD_NAV_LOITER_TIME, params=(NAN, 0.0, 0.0, NAN)), mavlink.MAV_MISSION_ACCEPTED),
    (waypoint(0, command=mavlink.MAV_CMD_NAV_LOITER_TIME, params=(-1.0, 0.0, 0.0, NAN)),
     mavlink.MAV_MISSION_INVALID_PARAM1),
    (waypoint(0, frame=MavFrame.LOCAL_NED, x=123456, y=-50000, z=-3.0), mavlink.MAV_MISSION_ACCEPTED),
    (waypoint(0, frame=mavlink.MAV_FRAME_GLOBAL_INT, up_m=DEFAULT_HOME[2] + 3.0), mavlink.MAV_MISSION_ACCEPTED),
    (waypoint(0, command=22, params=(NAN,) * 4, x=0, y=0, up_m=2.5), mavlink.MAV_MISSION_ACCEPTED),
    (waypoint(0, command=21, params=(NAN,) * 4, x=0, y=0, z=NAN), mavlink.MAV_MISSION_ACCEPTED),
    (waypoint(0, command=20, frame=2, params=(NAN,) * 4, x=0, y=0, z=NAN), mavlink.MAV_MISSION_ACCEPTED),
    (waypoint(0, x=0, y=0), mavlink.MAV_MISSION_INVALID_PARAM5_X),  # only takeoff and land mean "here" at 0, 0
])
def test_items_are_validated_on_arrival_with_the_specific_result(item, result):
    v = Vehicle()
    v.upload(mission(2))
    before = stored_bytes(v.store)
    v.send(count(1))
    assert acks(v.send(item)) == [result]
    assert (stored_bytes(v.store) == before) == (result != mavlink.MAV_MISSION_ACCEPTED)


def test_capacity_is_2000_items_and_one_more_is_no_space_at_count():
    v = Vehicle()
    assert acks(v.send(count(2001))) == [mavlink.MAV_MISSION_NO_SPACE] and not v.server.busy
    assert acks(v.upload(mission(2000))) == [mavlink.MAV_MISSION_ACCEPTED] and v.store.count == 2000


def test_messages_for_another_vehicle_are_ignored_without_a_reply():
    v = Vehicle()
    assert v.send(count(3, dst=(2, 1))) == [] and v.send(count(3, dst=(1, 50))) == []
    assert v.server.ignored == 2 and not v.server.busy
    assert v.send(count(1, dst=(1, 0)))[0].get_type() == "MISSION_REQUEST_INT"


def test_a_download_ends_with_its_last_item_and_the_last_item_can_be_requested_again():
    v = Vehicle()
    items = mission(3)
    v.upload(items)
    v.send(mavlink.MAVLink_mission_request_list_message(*VEHICLE, 0))
    for it in items:
        v.send(mavlink.MAVLink_mission_request_int_message(*VEHICLE, it.seq, 0))
    assert not v.server.busy and v.advance(6_000_000) == []  # no final ACK needed, no timeout either
    (again,) = v.send(mavlink.MAVLink_mission_request_int_message(*VEHICLE, 2, 0))
    assert again.get_type() == "MISSION_ITEM_INT" and again.seq == 2
