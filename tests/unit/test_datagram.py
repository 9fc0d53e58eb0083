"""parse_datagram's fast path against pymavlink's parser: whole frames give the same messages, a corrupt frame
is dropped whole, and what is not whole frames is left to pymavlink (walk_frames gives None)."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sim.mavlink import mavlink
from sim.mavlink.datagram import DatagramParser, new_parser, parse_datagram, walk_frames

pytestmark = pytest.mark.unit

MESSAGE_IDS = sorted(mavlink.mavlink_map)


def frame(msg_id: int, payload: bytes, seq: int = 0, v1: bool = False, flags: int = 0) -> bytes:
    """A frame built by hand, its checksum by pymavlink's x25crc."""
    sender = (245, 190)
    if v1:
        header = bytes([mavlink.PROTOCOL_MARKER_V1, len(payload), seq, *sender, msg_id])
    else:
        msg_id_bytes = msg_id.to_bytes(3, "little")
        header = bytes([mavlink.PROTOCOL_MARKER_V2, len(payload), flags, 0, seq, *sender, *msg_id_bytes])
    crc = mavlink.x25crc(header[1:] + payload)
    crc.accumulate(bytes([mavlink.mavlink_map[msg_id].crc_extra]))
    return header + payload + crc.crc.to_bytes(2, "little")


def pymavlink_messages(data: bytes) -> list:
    return [msg for msg in new_parser().parse_buffer(data) or [] if not isinstance(msg, mavlink.MAVLink_bad_data)]


frames = st.builds(lambda msg_id, payload, seq: frame(msg_id, payload[:mavlink.mavlink_map[msg_id].unpacker.size] or
                                                      b"\0", seq),
                   st.sampled_from(MESSAGE_IDS), st.binary(min_size=1, max_size=255), st.integers(0, 255))


@given(st.lists(frames, min_size=1, max_size=4))
def test_whole_frames_are_cut_and_decoded_as_pymavlink_decodes_them(datagram_frames):
    data = b"".join(datagram_frames)
    assert walk_frames(data) == datagram_frames
    messages, bad = parse_datagram(data)
    ours = [repr(msg.to_dict()) for msg in messages]  # repr: NaN fields compare equal
    assert ours == [repr(msg.to_dict()) for msg in pymavlink_messages(data)] and not bad


def test_a_frame_with_a_wrong_checksum_is_dropped_whole_and_its_neighbours_kept():
    good = frame(mavlink.MAVLINK_MSG_ID_HEARTBEAT, bytes(9))
    broken = bytearray(frame(mavlink.MAVLINK_MSG_ID_ATTITUDE, bytes(28)))
    broken[12] ^= 0x10
    messages, bad = parse_datagram(good + bytes(broken) + good)
    assert [msg.get_type() for msg in messages] == ["HEARTBEAT", "HEARTBEAT"] and bad


def test_an_unknown_incompatibility_flag_makes_a_frame_bad():
    assert parse_datagram(frame(mavlink.MAVLINK_MSG_ID_HEARTBEAT, bytes(9), flags=0x02)) == ([], True)


def test_a_mavlink_1_frame_is_walked_and_decoded():
    v1 = frame(mavlink.MAVLINK_MSG_ID_HEARTBEAT, bytes(9), v1=True)
    assert walk_frames(v1) == [v1]
    (msg,), bad = parse_datagram(v1)
    assert msg.get_type() == "HEARTBEAT" and not bad


@pytest.mark.parametrize("data", [
    frame(mavlink.MAVLINK_MSG_ID_HEARTBEAT, bytes(9))[:-1],                            # truncated
    frame(mavlink.MAVLINK_MSG_ID_HEARTBEAT, bytes(9)) + b"\x00",                       # a byte after the frame
    b"\xfd\x09\x00",                                                                   # a header cut short
], ids=["truncated", "trailing-byte", "short-header"])
def test_what_is_not_whole_frames_is_left_to_pymavlink(data):
    assert walk_frames(data) is None


def test_a_partial_frame_left_by_one_datagram_never_reaches_the_next():
    """DatagramParser keeps one pymavlink parser, and renews it after a datagram that ended inside a frame: the
    next datagram that is not whole frames goes to that parser, which would read it as the frame's rest."""
    heartbeat = frame(mavlink.MAVLINK_MSG_ID_HEARTBEAT, bytes(9))
    attitude = frame(mavlink.MAVLINK_MSG_ID_ATTITUDE, bytes(28))
    datagrams = DatagramParser()
    messages, bad = datagrams.parse(heartbeat + attitude[:20])
    assert [msg.get_type() for msg in messages] == ["HEARTBEAT"] and bad
    messages, bad = datagrams.parse(heartbeat + b"\x00")
    assert [msg.get_type() for msg in messages] == ["HEARTBEAT"] and bad
