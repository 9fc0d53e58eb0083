"""A raster canvas and a PNG writer (zlib, no imaging library): what the sweep's plots are drawn on."""

from __future__ import annotations

import pathlib
import struct
import zlib

import numpy as np

from sweep.font import GLYPH_ADVANCE, GLYPH_HEIGHT, GLYPH_WIDTH, glyph_rows, text_width_px

Rgb = tuple[int, int, int]
_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_COLOUR_TYPE_RGB = 2


def png_bytes(rgb: np.ndarray) -> bytes:
    """An (H, W, 3) uint8 image as a PNG file: 8-bit RGB, every row unfiltered, one IDAT chunk."""
    height, width, _ = rgb.shape
    rows = np.concatenate([np.zeros((height, 1), dtype=np.uint8), rgb.reshape(height, 3 * width)], axis=1)
    header = struct.pack(">IIBBBBB", width, height, 8, _COLOUR_TYPE_RGB, 0, 0, 0)
    return _SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", zlib.compress(rows.tobytes(), 9)) + \
        _chunk(b"IEND", b"")


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


class Canvas:
    """Pixels (x right, y down) with filled rectangles, lines and text."""

    def __init__(self, width_px: int, height_px: int, background: Rgb = (255, 255, 255)) -> None:
        self.pixels = np.empty((height_px, width_px, 3), dtype=np.uint8)
        self.pixels[:] = background

    @property
    def width_px(self) -> int:
        return self.pixels.shape[1]

    @property
    def height_px(self) -> int:
        return self.pixels.shape[0]

    def rect(self, x0: int, y0: int, x1: int, y1: int, colour: Rgb) -> None:
        """Fill [x0, x1) x [y0, y1), clipped to the canvas."""
        h, w = self.height_px, self.width_px
        xa, xb = sorted((min(max(x0, 0), w), min(max(x1, 0), w)))
        ya, yb = sorted((min(max(y0, 0), h), min(max(y1, 0), h)))
        self.pixels[ya:yb, xa:xb] = colour

    def hline(self, x0: int, x1: int, y: int, colour: Rgb) -> None:
        self.rect(x0, y, x1 + 1, y + 1, colour)

    def vline(self, x: int, y0: int, y1: int, colour: Rgb) -> None:
        self.rect(x, y0, x + 1, y1 + 1, colour)

    def text(self, x: int, y: int, text: str, colour: Rgb = (0, 0, 0), scale: int = 1, align: str = "left") -> None:
        """`text` with its top at y; `align` left, centre or right of x."""
        width = text_width_px(text, scale)
        x -= {"left": 0, "centre": width // 2, "right": width}[align]
        for i, char in enumerate(text):
            left = x + i * GLYPH_ADVANCE * scale
            for row, bits in enumerate(glyph_rows(char)):
                for column in range(GLYPH_WIDTH):
                    if bits & (1 << (GLYPH_WIDTH - 1 - column)):
                        self.rect(left + column * scale, y + row * scale, left + (column + 1) * scale,
                                  y + (row + 1) * scale, colour)

    @staticmethod
    def text_height_px(scale: int = 1) -> int:
        return GLYPH_HEIGHT * scale

    def png(self) -> bytes:
        return png_bytes(self.pixels)

    def save(self, path: pathlib.Path) -> None:
        path.write_bytes(self.png())
