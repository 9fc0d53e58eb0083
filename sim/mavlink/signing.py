"""MAVLink 2 message signing, as the signing specification defines it (pure; both sides use it).

A signed frame ends with a 13-byte block: link id (1 byte), timestamp (6 bytes, little endian,
10 us units since 2015-01-01 GMT) and signature, the first 6 bytes of
sha256(key + header + payload + crc + link id + timestamp).

`StreamVerifier.verify` checks the signature FIRST and only then the stream's timestamp, and moves
the stream's timestamp and the local clock only for a frame whose signature matched: stock
pymavlink stores the timestamp before it compares signatures, so one forged frame with a
far-future timestamp blocks the genuine sender's stream (timestamp poisoning). Streams are keyed
by (system, component, link id); a new stream must be at most one minute behind the local clock.

`SigningClock` is the local timestamp: at least the wall clock, at least what was stored (so it
never goes backwards across restarts), raised by correctly signed incoming frames, and one higher
for every frame signed. `FrameSigner` packs messages signed with it.
"""

import hashlib
import hmac
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from sim.mavlink.dialect import MAVLinkMessage, mavlink
from sim.mavlink.frame_pack import pack_frame, x25_crc

KEY_BYTES = 32
SIGNATURE_BLOCK_BYTES = 13
SIGNATURE_BYTES = 6
IFLAG_SIGNED = 0x01
SIGNING_EPOCH_UNIX_S = 1_420_070_400
TIMESTAMP_UNITS_PER_S = 100_000
NEW_STREAM_MAX_AGE = 60 * TIMESTAMP_UNITS_PER_S
"""A new stream whose first timestamp is more than a minute behind the local clock is a replay."""
_V2_MAGIC = 0xFD
_V2_HEADER_BYTES = 10
_CRC_BYTES = 2
DISABLED_KEY = bytes(KEY_BYTES)
"""SETUP_SIGNING with this key (and timestamp 0) turns signing off."""


def signing_timestamp(unix_s: float) -> int:
    """The signing timestamp (10 us units since 2015-01-01 GMT) of a Unix time."""
    return max(0, int((unix_s - SIGNING_EPOCH_UNIX_S) * TIMESTAMP_UNITS_PER_S))


def signature(key: bytes, signed_part: bytes) -> bytes:
    """The 48-bit signature of header + payload + crc + link id + timestamp."""
    return hashlib.sha256(key + signed_part).digest()[:SIGNATURE_BYTES]


@dataclass(frozen=True, slots=True)
class SignedFrame:
    """The signing block of one MAVLink 2 frame, and the bytes its signature covers."""

    system: int
    component: int
    link_id: int
    timestamp: int
    signature: bytes
    signed_part: bytes

    @property
    def stream(self) -> tuple[int, int, int]:
        return (self.system, self.component, self.link_id)


def signed_frame(frame: bytes) -> SignedFrame | None:
    """The signing block of `frame`, or None for a MAVLink 1 frame or an unsigned MAVLink 2 frame."""
    if not _is_signed_v2(frame):
        return None
    block = frame[-SIGNATURE_BLOCK_BYTES:]
    return SignedFrame(system=frame[5], component=frame[6], link_id=block[0],
                       timestamp=int.from_bytes(block[1:7], "little"), signature=bytes(block[7:]),
                       signed_part=bytes(frame[:-SIGNATURE_BYTES]))


def _is_signed_v2(frame: bytes) -> bool:
    """A whole MAVLink 2 frame with the signed flag and its signing block."""
    return (len(frame) >= _V2_HEADER_BYTES + _CRC_BYTES + SIGNATURE_BLOCK_BYTES and frame[0] == _V2_MAGIC
            and bool(frame[2] & IFLAG_SIGNED)
            and len(frame) == _V2_HEADER_BYTES + frame[1] + _CRC_BYTES + SIGNATURE_BLOCK_BYTES)


def without_signature(frame: bytes) -> bytes:
    """`frame` as it would travel unsigned: a signed MAVLink 2 frame loses its signing block and its signed flag,
    and its checksum (which covers the flags) is computed again; any other frame comes back as it is. Logs keep
    frames this way, as the signing specification asks: a log holds no signatures to replay or attack the key
    with. A frame of a message the dialect does not know keeps its signature (its checksum cannot be redone)."""
    if not _is_signed_v2(frame):
        return frame
    message = mavlink.mavlink_map.get(int.from_bytes(frame[7:_V2_HEADER_BYTES], "little"))
    if message is None:
        return frame
    body = bytes((frame[1], frame[2] & ~IFLAG_SIGNED)) + frame[3:_V2_HEADER_BYTES + frame[1]]
    return frame[:1] + body + x25_crc(body + bytes((message.crc_extra,))).to_bytes(_CRC_BYTES, "little")


class SigningClock:
    """The local signing timestamp; never below the wall clock or the stored value, never backwards."""

    def __init__(self, wall_clock_s: Callable[[], float], stored: int = 0) -> None:
        self._wall_clock_s = wall_clock_s
        self._timestamp = max(stored, signing_timestamp(wall_clock_s()))

    def now(self) -> int:
        """The local timestamp now (what a new incoming stream is compared with)."""
        self._timestamp = max(self._timestamp, signing_timestamp(self._wall_clock_s()))
        return self._timestamp

    def next_outgoing(self) -> int:
        """The timestamp for the next frame signed: one more than any used or seen before."""
        self._timestamp = max(self._timestamp + 1, signing_timestamp(self._wall_clock_s()))
        return self._timestamp

    def observe(self, timestamp: int) -> None:
        """A correctly signed frame's timestamp: the clock never falls behind the partner's."""
        self._timestamp = max(self._timestamp, timestamp)


class Verdict(Enum):
    """What verification made of one frame."""

    ACCEPTED = "accepted"
    UNSIGNED = "unsigned"
    BAD_SIGNATURE = "bad signature"
    REPLAYED = "timestamp not newer than its stream's"
    STALE_STREAM = "new stream more than a minute old"


class StreamVerifier:
    """Verifies signed frames against one key, keeping each (system, component, link) stream's timestamp."""

    def __init__(self, key: bytes, clock: SigningClock) -> None:
        if len(key) != KEY_BYTES:
            raise ValueError(f"a signing key is {KEY_BYTES} bytes, got {len(key)}")
        self._key = key
        self._clock = clock
        self._streams: dict[tuple[int, int, int], int] = {}

    def verify(self, frame: bytes) -> Verdict:
        """ACCEPTED moves the stream's timestamp and the clock; every other verdict changes nothing."""
        signed = signed_frame(frame)
        if signed is None:
            return Verdict.UNSIGNED
        if not hmac.compare_digest(signature(self._key, signed.signed_part), signed.signature):
            return Verdict.BAD_SIGNATURE
        last = self._streams.get(signed.stream)
        if last is not None and signed.timestamp <= last:
            return Verdict.REPLAYED
        if last is None and signed.timestamp + NEW_STREAM_MAX_AGE < self._clock.now():
            return Verdict.STALE_STREAM
        self._streams[signed.stream] = signed.timestamp
        self._clock.observe(signed.timestamp)
        return Verdict.ACCEPTED

    def stream_timestamp(self, system: int, component: int, link_id: int) -> int | None:
        return self._streams.get((system, component, link_id))


class FrameSigner:
    """Packs messages with one encoder, signed with `key` (when set) at the clock's next timestamp."""

    def __init__(self, encoder: mavlink.MAVLink, link_id: int, clock: SigningClock, key: bytes | None = None) -> None:
        self._encoder = encoder
        self._clock = clock
        encoder.signing.link_id = link_id
        self.key = key

    @property
    def key(self) -> bytes | None:
        return self._encoder.signing.secret_key

    @key.setter
    def key(self, key: bytes | None) -> None:
        self._encoder.signing.secret_key = key
        self._encoder.signing.sign_outgoing = key is not None

    def pack(self, msg: MAVLinkMessage) -> bytes:
        if self.key is None:
            return pack_frame(msg, self._encoder)
        self._encoder.signing.timestamp = self._clock.next_outgoing()
        return msg.pack(self._encoder)
