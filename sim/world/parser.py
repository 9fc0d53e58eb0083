"""Parser for the course map format, plus treehop's `# start` / `# goal` comments.

    # comment
    boundary xmin ymin zmin xmax ymax zmax
    block xmin ymin zmin xmax ymax zmax r g b
    # start x y z
    # goal x y z
    # start K x y z        (vehicle K's, counted from 0, for several vehicles in one world)
    # goal K x y z

Metres, ENU z up, colours 0-255. The boundary line may come anywhere; blank lines, CRLF
endings, a missing final newline and overlapping blocks are all accepted. Start and goal
are comments so that every course-format reader still accepts the file. Vehicle 0's point is
`# start 0 ...` or the plain `# start ...` line, not both.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from sim.errors import UserError
from sim.world.types import Block, Box, WorldMap

_BOX_FIELDS = ("xmin", "ymin", "zmin", "xmax", "ymax", "zmax")
_FIELDS = {"boundary": _BOX_FIELDS, "block": _BOX_FIELDS + ("r", "g", "b")}
_ENDPOINT_FIELDS = ("x", "y", "z")
_ENDPOINT_WORDS = ("start", "goal")
_AXES = "xyz"


class MapError(UserError):
    """A problem in a map file. str() is 'path:line: problem', or 'path: problem' for the whole file."""

    def __init__(self, path: str | pathlib.Path, line: int, problem: str) -> None:
        self.path = str(path)
        self.line = line
        self.problem = problem
        where = f"{self.path}:{line}" if line > 0 else self.path
        super().__init__(f"{where}: {problem}")


def load_map(path: str | pathlib.Path) -> WorldMap:
    """Read and parse a map file; raises MapError naming the file, line and problem."""
    path = pathlib.Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")  # an editor's byte-order mark is not a keyword
    except OSError as error:
        raise MapError(path, 0, f"cannot read the map file: {error.strerror or error}") from None
    except UnicodeDecodeError:
        raise MapError(path, 0, "the map file is not UTF-8 text") from None
    return parse_map(text, path)


def parse_map(text: str, path: str | pathlib.Path | None = None) -> WorldMap:
    """Parse map text (see the module docstring); `path` names the source in errors and on the result."""
    source = path if path is not None else "<map>"
    boundary: Box | None = None
    boundary_line = 0
    blocks: list[Block] = []
    endpoints: dict[str | tuple[str, int], tuple[np.ndarray, int]] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        fields = raw.split()
        if not fields:
            continue
        if fields[0].startswith("#"):
            _read_endpoint_comment(raw.strip()[1:].split(), source, number, endpoints)
            continue
        keyword = fields[0]
        if keyword not in _FIELDS:
            raise MapError(
                source, number, f"unknown keyword {keyword!r}: expected 'boundary' or 'block' (or '#' for a comment)"
            )
        values = _numbers(fields, _FIELDS[keyword], source, number)
        box = _box(values[:6], keyword, source, number)
        if keyword == "boundary":
            if boundary is not None:
                raise MapError(
                    source,
                    number,
                    f"a second boundary line (the first is on line {boundary_line}); a map has exactly one",
                )
            boundary, boundary_line = box, number
        else:
            blocks.append(Block(box=box, rgb=_rgb(values[6:], source, number), line=number))
    if boundary is None:
        raise MapError(source, 0, "no 'boundary xmin ymin zmin xmax ymax zmax' line; every map needs one")
    for block in blocks:
        _check_inside(block, boundary, source)
    return WorldMap(
        boundary=boundary,
        blocks=tuple(blocks),
        start_enu_m=endpoints.get("start", (None, 0))[0],
        goal_enu_m=endpoints.get("goal", (None, 0))[0],
        path=pathlib.Path(path) if path is not None else None,
        numbered={(key[0], key[1]): point for key, (point, _) in endpoints.items() if isinstance(key, tuple)},
    )


def _read_endpoint_comment(words: list[str], path, number: int, endpoints: dict) -> None:
    """`# start x y z` (key "start") or `# start K x y z` (key ("start", K)); vehicle 0 may have only one."""
    if not words or words[0] not in _ENDPOINT_WORDS:
        return
    role, fields = words[0], words[1:]
    key: str | tuple[str, int] = role
    label = role
    if len(fields) == len(_ENDPOINT_FIELDS) + 1:
        if not fields[0].isdigit():
            raise MapError(path, number, f"'# {role} K x y z': the vehicle number K is {fields[0]!r}, "
                                         "not a whole number from 0")
        key, label, fields = (role, int(fields[0])), f"{role} {int(fields[0])}", fields[1:]
    same = (role, 0) if key == role else role if key == (role, 0) else key
    for taken in (key, same):
        if taken in endpoints:
            raise MapError(path, number, f"a second '# {label}' line (the first is on line {endpoints[taken][1]})")
    values = _numbers(["# " + label] + fields, _ENDPOINT_FIELDS, path, number)
    endpoints[key] = (np.array(values), number)


def _numbers(fields: list[str], names: tuple[str, ...], path, number: int) -> list[float]:
    keyword = fields[0]
    if len(fields) - 1 != len(names):
        raise MapError(
            path, number, f"'{keyword}' needs {len(names)} numbers ({' '.join(names)}), found {len(fields) - 1}"
        )
    values = []
    for name, word in zip(names, fields[1:], strict=True):
        try:
            value = float(word)
        except ValueError:
            raise MapError(path, number, f"'{keyword}' field {name} is {word!r}, not a number") from None
        if not math.isfinite(value):
            raise MapError(path, number, f"'{keyword}' field {name} is {word!r}; numbers must be finite")
        values.append(value)
    return values


def _box(values: list[float], keyword: str, path, number: int) -> Box:
    for axis in range(3):
        low, high = values[axis], values[axis + 3]
        if not low < high:
            name = _AXES[axis]
            raise MapError(
                path, number, f"{keyword} has {name}min {low:g} >= {name}max {high:g}; min must be below max"
            )
    return Box(min_m=np.array(values[:3]), max_m=np.array(values[3:]))


def _rgb(values: list[float], path, number: int) -> tuple[int, int, int]:
    for channel, value in zip("rgb", values, strict=True):
        if not 0.0 <= value <= 255.0:
            raise MapError(path, number, f"colour {channel}={value:g} is outside 0-255")
    return tuple(int(round(v)) for v in values)  # type: ignore[return-value]


def _check_inside(block: Block, boundary: Box, path) -> None:
    outside = np.any(block.box.max_m <= boundary.min_m) or np.any(block.box.min_m >= boundary.max_m)
    if outside:
        raise MapError(
            path,
            block.line,
            f"block {block.box.describe()} lies wholly outside the boundary {boundary.describe()}",
        )
