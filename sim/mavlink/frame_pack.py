"""pack_frame: an unsigned MAVLink 2 frame, byte for byte as pymavlink's `msg.pack(encoder)` builds it, cheaply.

pymavlink's pack builds a header object, copies the frame through bytearrays and, without
the optional `fastcrc` package (not a treehop dependency), computes the X.25 checksum in a
Python loop over every byte: tens of microseconds a message, and the autopilot sends about
550 a simulated second. Here each message class gets a plan once (its payload struct, a getter
of its fields in wire order, its id and CRC extra), and the checksum is binascii's C
`crc_hqx`: MAVLink's CRC-16/MCRF4XX is the bit-reflected form of the CCITT CRC that crc_hqx
computes (same polynomial and initial value, no final xor), so reversing the bits of each
input byte and of the 16-bit result turns one into the other. The payload's trailing zero
bytes are cut as MAVLink 2 (and pymavlink) do, keeping at least one.

Messages with character fields (STATUSTEXT, PARAM_VALUE, ...) are packed by pymavlink, which
encodes their strings; so is everything signed (sim.mavlink.signing). The sequence number is
the encoder's, and neither call advances it: the link does.
"""

from __future__ import annotations

import binascii
import operator
import struct
from collections.abc import Callable
from dataclasses import dataclass

from sim.mavlink.dialect import MAVLinkMessage, mavlink

_REVERSED_BITS = bytes(int(f"{i:08b}"[::-1], 2) for i in range(256))
_HEADER = struct.Struct("<BBBBBBBHB")
_CRC = struct.Struct("<H")
_CRC_INIT = 0xFFFF


def x25_crc(data: bytes) -> int:
    """MAVLink's checksum (CRC-16/MCRF4XX, as pymavlink's x25crc) of data."""
    crc = binascii.crc_hqx(data.translate(_REVERSED_BITS), _CRC_INIT)
    return (_REVERSED_BITS[crc & 0xFF] << 8) | _REVERSED_BITS[crc >> 8]


@dataclass(frozen=True, slots=True)
class _Plan:
    payload: struct.Struct
    fields: Callable[[MAVLinkMessage], tuple]
    arrays: tuple[int, ...]
    """The positions of the array fields among the fields, whose elements are packed one by one."""
    msg_id: int
    crc_extra: bytes


_plans: dict[type, _Plan | None] = {}


def _plan(cls: type) -> _Plan | None:
    """The class's plan, or None when pymavlink must pack it (character fields)."""
    unpacker: struct.Struct = cls.unpacker  # type: ignore[attr-defined]
    if "s" in unpacker.format or "c" in unpacker.format:
        return None
    names = cls.ordered_fieldnames  # type: ignore[attr-defined]
    getter = operator.attrgetter(*names)
    fields = getter if len(names) > 1 else lambda msg: (getter(msg),)
    arrays = tuple(i for i, length in enumerate(cls.array_lengths) if length)  # type: ignore[attr-defined]
    return _Plan(unpacker, fields, arrays, cls.id, bytes((cls.crc_extra,)))  # type: ignore[attr-defined]


def pack_frame(msg: MAVLinkMessage, encoder: mavlink.MAVLink) -> bytes:
    """msg as an unsigned MAVLink 2 frame from encoder's system and component, at encoder.seq."""
    cls = type(msg)
    if cls in _plans:
        plan = _plans[cls]
    else:
        plan = _plans[cls] = _plan(cls)
    if plan is None:
        return msg.pack(encoder)
    values: tuple | list = plan.fields(msg)
    if plan.arrays:
        values = _flattened(values, plan.arrays)
    payload = plan.payload.pack(*values).rstrip(b"\0") or b"\0"
    msg_id = plan.msg_id
    header = _HEADER.pack(mavlink.PROTOCOL_MARKER_V2, len(payload), 0, 0, encoder.seq, encoder.srcSystem,
                          encoder.srcComponent, msg_id & 0xFFFF, msg_id >> 16)
    body = header[1:] + payload
    return header[:1] + body + _CRC.pack(x25_crc(body + plan.crc_extra))


def _flattened(values: tuple | list, arrays: tuple[int, ...]) -> list:
    out: list = []
    start = 0
    for i in arrays:
        out += values[start:i]
        out += values[i]
        start = i + 1
    out += values[start:]
    return out
