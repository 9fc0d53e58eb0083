"""MAVLink 2 signing (sim/mavlink/signing.py) against a fake clock: the acceptance rules, their order, the clock."""

import os

os.environ["MAVLINK20"] = "1"

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.errors import UserError
from sim.mavlink.signing import (
    NEW_STREAM_MAX_AGE,
    SIGNING_EPOCH_UNIX_S,
    FrameSigner,
    SigningClock,
    StreamVerifier,
    Verdict,
    signed_frame,
    signing_timestamp,
    without_signature,
)
from sim.mavlink.signing_key import key_from_passphrase, parse_key, read_key_file, write_key_file

pytestmark = pytest.mark.unit

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))
NOW_S = SIGNING_EPOCH_UNIX_S + 365 * 86400.0


class FakeWall:
    def __init__(self, unix_s: float = NOW_S) -> None:
        self.unix_s = unix_s

    def __call__(self) -> float:
        return self.unix_s


def arm() -> mavlink.MAVLink_message:
    return mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)


def sender(key: bytes, link_id: int = 0, wall: FakeWall | None = None, system: int = 255) -> FrameSigner:
    encoder = mavlink.MAVLink(None, srcSystem=system, srcComponent=190)
    return FrameSigner(encoder, link_id, SigningClock(wall or FakeWall()), key)


def test_timestamp_units_and_epoch() -> None:
    assert signing_timestamp(SIGNING_EPOCH_UNIX_S) == 0
    assert signing_timestamp(SIGNING_EPOCH_UNIX_S + 1.5) == 150_000
    assert NEW_STREAM_MAX_AGE == 6_000_000


def test_a_frame_signed_with_the_key_is_accepted_once() -> None:
    frame = sender(KEY).pack(arm())
    verifier = StreamVerifier(KEY, SigningClock(FakeWall()))
    assert verifier.verify(frame) is Verdict.ACCEPTED
    assert verifier.verify(frame) is Verdict.REPLAYED  # byte-exact replay


def test_pymavlink_reads_our_signature_as_valid() -> None:
    frame = sender(KEY).pack(arm())
    receiver = mavlink.MAVLink(None)
    receiver.signing.secret_key = KEY
    (msg,) = receiver.parse_buffer(frame)
    assert msg.get_signed() and receiver.signing.goodsig_count == 1


def test_unsigned_and_mavlink1_frames_are_unsigned() -> None:
    encoder = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    verifier = StreamVerifier(KEY, SigningClock(FakeWall()))
    assert verifier.verify(arm().pack(encoder)) is Verdict.UNSIGNED
    assert verifier.verify(arm().pack(encoder, force_mavlink1=True)) is Verdict.UNSIGNED


def test_a_log_keeps_a_signed_frame_as_it_would_travel_unsigned() -> None:
    encoder = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    for message in (arm(), mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)):
        signed = sender(KEY).pack(message)
        encoder.seq = signed[4]
        stripped = without_signature(signed)
        assert signed_frame(stripped) is None and stripped == message.pack(encoder)
        (parsed,) = mavlink.MAVLink(None).parse_buffer(stripped)  # a valid frame: pymavlink checks its CRC
        assert parsed.get_type() == message.get_type() and not parsed.get_signed()
    unsigned = arm().pack(encoder)
    assert without_signature(unsigned) == unsigned and without_signature(unsigned[:5]) == unsigned[:5]


def test_wrong_key_and_changed_link_id_are_bad_signatures() -> None:
    verifier = StreamVerifier(KEY, SigningClock(FakeWall()))
    assert verifier.verify(sender(OTHER_KEY).pack(arm())) is Verdict.BAD_SIGNATURE
    frame = bytearray(sender(KEY, link_id=3).pack(arm()))
    frame[-13] = 4  # the same frame claiming another link: its signature covers the link id
    assert verifier.verify(bytes(frame)) is Verdict.BAD_SIGNATURE
    assert verifier.stream_timestamp(255, 190, 3) is None and verifier.stream_timestamp(255, 190, 4) is None


def test_a_new_stream_more_than_a_minute_old_is_refused() -> None:
    wall = FakeWall()
    verifier = StreamVerifier(KEY, SigningClock(wall))
    old = sender(KEY, wall=FakeWall(NOW_S - 61.0)).pack(arm())
    assert verifier.verify(old) is Verdict.STALE_STREAM
    recent = sender(KEY, link_id=1, wall=FakeWall(NOW_S - 59.0)).pack(arm())
    assert verifier.verify(recent) is Verdict.ACCEPTED


def test_streams_are_per_system_component_and_link() -> None:
    verifier = StreamVerifier(KEY, SigningClock(FakeWall()))
    wall = FakeWall()
    first = sender(KEY, link_id=0, wall=wall).pack(arm())
    other_link = sender(KEY, link_id=1, wall=wall).pack(arm())  # the same timestamp on another stream
    assert verifier.verify(first) is Verdict.ACCEPTED
    assert verifier.verify(other_link) is Verdict.ACCEPTED
    assert signed_frame(first).timestamp == signed_frame(other_link).timestamp


def test_a_forged_far_future_timestamp_does_not_poison_the_stream() -> None:
    """Scenario 21: a wrong-key frame on the GCS's (sys, comp, link) with ts + 1e9 changes nothing."""
    clock = SigningClock(FakeWall())
    verifier = StreamVerifier(KEY, clock)
    genuine = sender(KEY)
    assert verifier.verify(genuine.pack(arm())) is Verdict.ACCEPTED
    before = (verifier.stream_timestamp(255, 190, 0), clock.now())
    forger = sender(OTHER_KEY, wall=FakeWall(NOW_S + 1e9 / 1e5))
    assert verifier.verify(forger.pack(arm())) is Verdict.BAD_SIGNATURE
    assert (verifier.stream_timestamp(255, 190, 0), clock.now()) == before
    assert verifier.verify(genuine.pack(arm())) is Verdict.ACCEPTED


def test_stock_pymavlink_is_poisoned_by_the_same_forgery() -> None:
    """Why treehop verifies itself: pymavlink 2.4.50 stores the timestamp before comparing signatures."""
    receiver = mavlink.MAVLink(None)
    receiver.robust_parsing = True
    receiver.signing.secret_key = KEY
    receiver.signing.timestamp = signing_timestamp(NOW_S)
    genuine = sender(KEY)
    assert receiver.parse_buffer(genuine.pack(arm()))[0].get_type() == "COMMAND_LONG"
    receiver.parse_buffer(sender(OTHER_KEY, wall=FakeWall(NOW_S + 1e4)).pack(arm()))
    after = receiver.parse_buffer(genuine.pack(arm()))
    assert [m.get_type() for m in after] == ["BAD_DATA"]  # the genuine frame is now refused


def test_the_clock_never_goes_backwards() -> None:
    wall = FakeWall()
    stored = signing_timestamp(NOW_S) + 500_000
    clock = SigningClock(wall, stored=stored)
    assert clock.now() == stored  # started from max(clock, stored)
    first = clock.next_outgoing()
    wall.unix_s -= 3600.0  # the wall clock steps back an hour
    assert clock.next_outgoing() == first + 1
    clock.observe(first + 10)
    assert clock.next_outgoing() == first + 11
    clock.observe(5)
    assert clock.now() == first + 11
    wall.unix_s = NOW_S + 100.0
    assert clock.now() == signing_timestamp(NOW_S + 100.0)


def test_every_signed_frame_gets_a_new_timestamp() -> None:
    signer = sender(KEY)
    stamps = [signed_frame(signer.pack(arm())).timestamp for _ in range(5)]
    assert stamps == sorted(set(stamps)) and len(stamps) == 5


def test_without_a_key_nothing_is_signed() -> None:
    signer = sender(KEY)
    signer.key = None
    assert signed_frame(signer.pack(arm())) is None


def test_key_files(tmp_path) -> None:
    path = tmp_path / "key"
    write_key_file(path, KEY)
    assert oct(path.stat().st_mode & 0o777) == "0o600"
    assert read_key_file(path) == KEY
    raw = tmp_path / "raw"
    raw.write_bytes(KEY)
    assert read_key_file(raw) == KEY
    assert parse_key(b"  " + KEY.hex().upper().encode() + b"\n", "k") == KEY
    with pytest.raises(UserError, match="existing key is never overwritten"):
        write_key_file(path, OTHER_KEY)
    assert read_key_file(path) == KEY
    for bad in (b"", b"abc", KEY[:31], b"zz" * 32):
        with pytest.raises(UserError, match="32 bytes"):
            parse_key(bad, "k")
    with pytest.raises(UserError, match="No such file"):
        read_key_file(tmp_path / "missing")
    assert key_from_passphrase("secret") == bytes.fromhex(
        "2bb80d537b1da3e38bd30361aa855686bde0eacd7162fef6a25fe97bf527a25b")
