"""Reading back the 8-bit RGB PNGs the sweep writes (chunk CRCs checked, filter 0 rows), for tests."""

import pathlib
import struct
import zlib

import numpy as np

SIGNATURE = b"\x89PNG\r\n\x1a\n"


def read_png(data: bytes | pathlib.Path) -> np.ndarray:
    raw = data.read_bytes() if isinstance(data, pathlib.Path) else data
    assert raw[:8] == SIGNATURE
    offset, chunks = 8, {}
    while offset < len(raw):
        (length,) = struct.unpack(">I", raw[offset:offset + 4])
        kind, body = raw[offset + 4:offset + 8], raw[offset + 8:offset + 8 + length]
        (crc,) = struct.unpack(">I", raw[offset + 8 + length:offset + 12 + length])
        assert crc == zlib.crc32(kind + body), kind
        chunks[kind] = chunks.get(kind, b"") + body
        offset += 12 + length
    width, height, depth, colour, _, _, _ = struct.unpack(">IIBBBBB", chunks[b"IHDR"])
    assert (depth, colour) == (8, 2) and b"IEND" in chunks
    rows = np.frombuffer(zlib.decompress(chunks[b"IDAT"]), dtype=np.uint8).reshape(height, 1 + 3 * width)
    assert not rows[:, 0].any()  # every row unfiltered
    return rows[:, 1:].reshape(height, width, 3)
