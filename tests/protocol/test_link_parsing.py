"""One datagram at a time: a broken frame costs only its own datagram (no sockets here; see tests/sitl)."""

import os

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink.datagram import parse_datagram

pytestmark = pytest.mark.protocol

M = mavlink


def heartbeat_bytes(seq=0):
    encoder = M.MAVLink(None, srcSystem=245, srcComponent=190)
    encoder.seq = seq
    return M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3).pack(encoder)


def test_a_valid_datagram_decodes():
    (msg,), bad = parse_datagram(heartbeat_bytes())
    assert msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == 245 and not bad


def test_two_frames_in_one_datagram_both_decode():
    messages, bad = parse_datagram(heartbeat_bytes(1) + heartbeat_bytes(2))
    assert [m.get_seq() for m in messages] == [1, 2] and not bad


@pytest.mark.parametrize("broken", [
    heartbeat_bytes()[:10],                                  # truncated frame
    heartbeat_bytes()[:-1] + bytes([heartbeat_bytes()[-1] ^ 0xFF]),  # wrong CRC
    b"\xfd\xff" + bytes(30),                                 # a length byte that promises 255 bytes
    b"junk that is not mavlink",
    b"\x00" + heartbeat_bytes(),                              # a datagram starts with its first frame
])
def test_a_broken_datagram_is_bad_and_the_next_one_still_parses(broken):
    assert parse_datagram(broken) == ([], True)
    (msg,), bad = parse_datagram(heartbeat_bytes())
    assert msg.get_type() == "HEARTBEAT" and not bad


def test_a_whole_frame_before_a_truncated_one_decodes_and_the_datagram_is_bad():
    (msg,), bad = parse_datagram(heartbeat_bytes() + heartbeat_bytes()[:10])
    assert msg.get_type() == "HEARTBEAT" and bad


def test_an_unknown_message_id_is_counted_as_bad():
    frame = bytearray(heartbeat_bytes())
    frame[7:10] = (0x39, 0x30, 0x00)  # msgid 12345, which the common dialect does not define
    assert parse_datagram(bytes(frame)) == ([], True)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=300))
def test_random_bytes_never_raise(data):
    messages, bad = parse_datagram(data)
    assert isinstance(messages, list) and isinstance(bad, bool)


def test_random_datagrams_from_os_urandom_never_yield_messages_silently():
    for _ in range(200):
        messages, bad = parse_datagram(os.urandom(64))
        assert bad or messages == []
