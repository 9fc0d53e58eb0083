"""A 5x7 bitmap font (capitals, digits and the punctuation plots need), for text in the sweep's PNGs.

Each glyph is seven rows, top first, as two hex digits whose low five bits are the pixels (bit 4 the
leftmost). Lower-case letters are drawn as capitals; a character the font lacks is drawn as '?'.
"""

GLYPH_WIDTH, GLYPH_HEIGHT, GLYPH_ADVANCE = 5, 7, 6

_GLYPHS = {
    "0": "0E11131519110E", "1": "040C040404040E", "2": "0E11010204081F", "3": "1F02040201110E",
    "4": "02060A121F0202", "5": "1F101E0101110E", "6": "0608101E11110E", "7": "1F010204080808",
    "8": "0E11110E11110E", "9": "0E11110F01020C", "A": "0E1111111F1111", "B": "1E11111E11111E",
    "C": "0E11101010110E", "D": "1C12111111121C", "E": "1F10101E10101F",
    "F": "1F10101E101010", "G": "0E11101711110F", "H": "1111111F111111",
    "I": "0E04040404040E", "J": "0702020202120C", "K": "11121418141211", "L": "1010101010101F",
    "M": "111B1515111111", "N": "11111915131111", "O": "0E11111111110E", "P": "1E11111E101010",
    "Q": "0E11111115120D", "R": "1E11111E141211", "S": "0F10100E01011E", "T": "1F040404040404",
    "U": "1111111111110E", "V": "11111111110A04", "W": "1111111515150A", "X": "11110A040A1111",
    "Y": "1111110A040404", "Z": "1F01020408101F", " ": "00000000000000", ".": "00000000000C0C",
    ",": "000000000C0408", "-": "0000001F000000", "+": "0004041F040400",
    "%": "18190204081303", "/": "00010204081000", "(": "02040808080402", ")": "08040202020408",
    ":": "000C0C000C0C00", ";": "000C0C000C0408", "_": "0000000000001F", "=": "00001F001F0000", "<": "02040810080402",
    ">": "08040201020408", "?": "0E110102040004"
}


def glyph_rows(char: str) -> list[int]:
    """The seven rows of `char`'s glyph."""
    code = _GLYPHS.get(char.upper(), _GLYPHS["?"])
    return [int(code[i:i + 2], 16) for i in range(0, 2 * GLYPH_HEIGHT, 2)]


def text_width_px(text: str, scale: int = 1) -> int:
    return max(0, len(text) * GLYPH_ADVANCE - 1) * scale
