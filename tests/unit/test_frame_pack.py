"""pack_frame against pymavlink: the same bytes for every message of the common dialect, and the same checksum."""

import random
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sim.mavlink import mavlink
from sim.mavlink.frame_pack import pack_frame, x25_crc

pytestmark = pytest.mark.unit

_INTEGER_BITS = {"int8_t": 8, "int16_t": 16, "int32_t": 32, "int64_t": 64}
_UNSIGNED_BITS = {"uint8_t": 8, "uint16_t": 16, "uint32_t": 32, "uint64_t": 64, "uint8_t_mavlink_version": 8}
MESSAGE_CLASSES = sorted((cls for cls in mavlink.mavlink_map.values()), key=lambda cls: cls.id)


def _value(kind: str, rng: random.Random, zero: bool):
    if kind == "char":  # pymavlink packs messages with characters itself
        return b"" if zero else b"text"[: rng.randrange(5)]
    if zero:
        return 0.0 if kind in ("float", "double") else 0
    if kind in _UNSIGNED_BITS:
        return rng.randrange(2 ** _UNSIGNED_BITS[kind])
    if kind in _INTEGER_BITS:
        bits = _INTEGER_BITS[kind]
        return rng.randrange(-(2 ** (bits - 1)), 2 ** (bits - 1))
    if kind == "float":
        return struct.unpack("<f", struct.pack("<f", rng.uniform(-1e4, 1e4)))[0]
    if kind == "double":
        return rng.uniform(-1e6, 1e6)
    raise AssertionError(f"a field type this test does not know: {kind}")


def _message(cls, rng: random.Random, zero: bool = False):
    args = []
    for name, kind in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        length = cls.array_lengths[cls.ordered_fieldnames.index(name)]
        if length and kind != "char":
            args.append([_value(kind, rng, zero) for _ in range(length)])
        else:
            args.append(_value(kind, rng, zero))
    return cls(*args)


@pytest.mark.parametrize("cls", MESSAGE_CLASSES, ids=lambda cls: cls.msgname)
def test_every_message_packs_to_pymavlinks_bytes(cls):
    rng = random.Random(cls.id)
    for trial in range(6):
        encoder = mavlink.MAVLink(None, srcSystem=rng.randrange(1, 256), srcComponent=rng.randrange(256))
        encoder.seq = rng.randrange(256)
        msg = _message(cls, rng, zero=trial == 0)  # all zeros: the payload is cut to one byte
        assert pack_frame(msg, encoder) == msg.pack(encoder)


@given(st.binary(max_size=300))
def test_the_checksum_is_pymavlinks_x25(data):
    assert x25_crc(data) == mavlink.x25crc(data).crc
