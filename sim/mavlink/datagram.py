"""One UDP datagram of MAVLink on its own: `parse_datagram` (and `DatagramParser`, which reuses one pymavlink
parser across datagrams), for both sides' links, and its fast path `walk_frames`.

Each datagram is parsed on its own, so a truncated or corrupt frame can never swallow the bytes of
the next (pymavlink keeps partial frames across calls). Cheap checks come first, so that a flood
of junk costs little: a peer's datagram starts with a frame, and one shorter than its first
frame's length is truncated. A peer's datagram is whole frames back to back: `walk_frames` cuts
it at the boundaries the length bytes give, and each frame goes straight to pymavlink's decode,
which checks its checksum. That skips pymavlink's byte-by-byte parser: a fifth less for a good
frame, and a fifth of the cost of a frame with a wrong checksum, which the parser follows by
searching the frame's own bytes again for another. A frame that fails is dropped whole, as the
MAVLink C library's parser drops it. A datagram that is not whole frames (a fragment, bytes
between frames) is left to pymavlink's robust parser, which makes what it can of it.
"""

from __future__ import annotations

from sim.mavlink.dialect import mavlink
from sim.mavlink.signing import SIGNATURE_BLOCK_BYTES

_V1_OVERHEAD = 8  # magic, len, seq, sys, comp, msgid, 2 CRC bytes
_V2_OVERHEAD = 12  # magic, len, incompat, compat, seq, sys, comp, 3 msgid bytes, 2 CRC bytes
_V1_HEADER = 6
_V2_HEADER = 10
_MAGICS = (mavlink.PROTOCOL_MARKER_V2, mavlink.PROTOCOL_MARKER_V1)
_BAD_MESSAGE_TYPES = (mavlink.MAVLink_bad_data, mavlink.MAVLink_unknown)


def frame_length(data: bytes, at: int = 0) -> int:
    """The length the frame starting at `at` announces (header, payload, CRC, signature); 0 if too short to say."""
    if len(data) - at < 3:
        return 0
    if data[at] == mavlink.PROTOCOL_MARKER_V1:
        return _V1_OVERHEAD + data[at + 1]
    signed = data[at + 2] & mavlink.MAVLINK_IFLAG_SIGNED
    return _V2_OVERHEAD + data[at + 1] + (SIGNATURE_BLOCK_BYTES if signed else 0)


def walk_frames(data: bytes) -> list[bytes] | None:
    """`data` cut into the frames its length bytes announce, when they fill it exactly; otherwise None."""
    frames: list[bytes] = []
    at = 0
    while at < len(data):
        header = _V2_HEADER if data[at] == mavlink.PROTOCOL_MARKER_V2 else _V1_HEADER
        end = at + frame_length(data, at)
        if data[at] not in _MAGICS or len(data) - at < header or end > len(data):
            return None
        frames.append(data[at:end])
        at = end
    return frames


def parse_datagram(data: bytes, parser: mavlink.MAVLink | None = None) -> tuple[list[mavlink.MAVLink_message], bool]:
    """Decode one UDP datagram on its own. Returns (the valid messages, whether any part was bad).

    `parser` (one of `new_parser()`) saves building one per datagram; it must be replaced when
    `parser.buf_len()` is not 0 afterwards, since it then holds a partial frame: `DatagramParser` does both.
    """
    if data and (data[0] not in _MAGICS or len(data) < frame_length(data)):
        return [], True
    parser = parser or new_parser()
    frames = walk_frames(data)
    if frames is not None:
        return _decoded(frames, parser)
    try:
        decoded = parser.parse_buffer(data) or []
    except Exception:  # third-party decoding of untrusted bytes: a failure costs this datagram only
        return [], True
    good = [msg for msg in decoded if not isinstance(msg, _BAD_MESSAGE_TYPES)]
    leftover = parser.buf_len() > 0
    return good, leftover or len(good) != len(decoded)


class DatagramParser:
    """`parse_datagram` with one pymavlink parser kept across datagrams, renewed after one that left a partial
    frame in it."""

    def __init__(self) -> None:
        self._parser = new_parser()

    def parse(self, data: bytes) -> tuple[list[mavlink.MAVLink_message], bool]:
        result = parse_datagram(data, self._parser)
        if self._parser.buf_len():
            self._parser = new_parser()
        return result


def new_parser() -> mavlink.MAVLink:
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    return parser


def _decoded(frames: list[bytes], parser: mavlink.MAVLink) -> tuple[list[mavlink.MAVLink_message], bool]:
    good = []
    for frame in frames:
        if frame[0] == mavlink.PROTOCOL_MARKER_V2 and frame[2] & ~mavlink.MAVLINK_IFLAG_SIGNED:
            continue  # an incompatibility flag this side does not know: pymavlink's parser refuses the frame too
        try:
            msg = parser.decode(bytearray(frame))
        except Exception:  # a wrong checksum (pymavlink's MAVError), or a payload it cannot unpack: this frame only
            continue
        if not isinstance(msg, mavlink.MAVLink_unknown):
            good.append(msg)
    return good, len(good) != len(frames)
