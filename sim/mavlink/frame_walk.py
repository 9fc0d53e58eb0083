"""walk_frames: the MAVLink frames a datagram is made of, each checksum checked, without pymavlink's parser.

A peer's datagram is whole frames back to back. Their boundaries follow from the length bytes and
their checksums from binascii (sim.mavlink.frame_pack.x25_crc), so a frame that fails costs about
a microsecond, where pymavlink's byte-by-byte parser spends tens of them on it and then searches
its bytes again for a frame inside. A flood of corrupt frames is therefore cheap to refuse. A frame
that fails is dropped whole, as the MAVLink C library's parser drops it. Only the frames that pass
go on to pymavlink's decode. A datagram that is not whole frames (a fragment, bytes between
frames, a message id the dialect does not define) gives None, and pymavlink's robust parser makes
what it can of it.
"""

from __future__ import annotations

from dataclasses import dataclass

from sim.mavlink.dialect import mavlink
from sim.mavlink.frame_pack import x25_crc
from sim.mavlink.signing import SIGNATURE_BLOCK_BYTES

_V1_OVERHEAD = 8  # magic, len, seq, sys, comp, msgid, 2 CRC bytes
_V2_OVERHEAD = 12  # magic, len, incompat, compat, seq, sys, comp, 3 msgid bytes, 2 CRC bytes
_V1_HEADER = 6
_V2_HEADER = 10
_CRC_BYTES = 2
_MAGICS = (mavlink.PROTOCOL_MARKER_V2, mavlink.PROTOCOL_MARKER_V1)


@dataclass(frozen=True, slots=True)
class FrameWalk:
    """A datagram cut into its frames."""

    frames: list[bytes]
    """The frames whose checksum and flags hold, in order."""
    corrupt: int
    """Frames dropped for a wrong checksum or an incompatibility flag this side does not know."""


def starts_with_magic(data: bytes) -> bool:
    return bool(data) and data[0] in _MAGICS


def frame_length(data: bytes, at: int = 0) -> int:
    """The length the frame starting at `at` announces (header, payload, CRC, signature); 0 if too short to say."""
    if len(data) - at < 3:
        return 0
    if data[at] == mavlink.PROTOCOL_MARKER_V1:
        return _V1_OVERHEAD + data[at + 1]
    signed = data[at + 2] & mavlink.MAVLINK_IFLAG_SIGNED
    return _V2_OVERHEAD + data[at + 1] + (SIGNATURE_BLOCK_BYTES if signed else 0)


def walk_frames(data: bytes) -> FrameWalk | None:
    """`data` cut into frames when it is whole frames of defined messages, back to back; otherwise None."""
    frames: list[bytes] = []
    corrupt = 0
    at = 0
    while at < len(data):
        magic = data[at]
        if magic == mavlink.PROTOCOL_MARKER_V2 and len(data) - at >= _V2_HEADER:
            flags = data[at + 2]
            msg_id = data[at + 7] | data[at + 8] << 8 | data[at + 9] << 16
        elif magic == mavlink.PROTOCOL_MARKER_V1 and len(data) - at >= _V1_HEADER:
            flags, msg_id = 0, data[at + 5]
        else:
            return None
        end = at + frame_length(data, at)
        message_class = mavlink.mavlink_map.get(msg_id)
        if end > len(data) or message_class is None:
            return None
        crc_at = end - _CRC_BYTES - (SIGNATURE_BLOCK_BYTES if flags & mavlink.MAVLINK_IFLAG_SIGNED else 0)
        checksum = x25_crc(data[at + 1:crc_at] + bytes((message_class.crc_extra,)))
        if flags & ~mavlink.MAVLINK_IFLAG_SIGNED or checksum != data[crc_at] | data[crc_at + 1] << 8:
            corrupt += 1
        else:
            frames.append(data[at:end])
        at = end
    return FrameWalk(frames, corrupt)
