"""The map parser: the course format's quirks, start/goal comments, and one clear error per broken file."""

import pathlib

import numpy as np
import pytest

from sim.errors import UserError
from sim.world import MapError, load_map, parse_map
from tests.conftest import PROJECT_ROOT, shared_maps, shipped_maps

pytestmark = pytest.mark.unit

BAD_MAPS = PROJECT_ROOT / "tests" / "fixtures" / "bad_maps"

# fixture file -> (line named in the error, 0 for the whole file; words the problem must contain)
EXPECTED_ERRORS = {
    "no_boundary.txt": (0, "no 'boundary"),
    "two_boundaries.txt": (3, "second boundary line (the first is on line 1)"),
    "wrong_field_count.txt": (2, "'block' needs 9 numbers"),
    "word_for_number.txt": (2, "field zmin is 'zero', not a number"),
    "nan.txt": (2, "field xmax is 'nan'; numbers must be finite"),
    "infinity.txt": (1, "field ymax is 'inf'; numbers must be finite"),
    "min_not_below_max.txt": (3, "ymin 5 >= ymax 4"),
    "unknown_keyword.txt": (2, "unknown keyword 'box'"),
    "block_outside.txt": (3, "wholly outside the boundary"),
    "rgb_out_of_range.txt": (2, "colour r=256 is outside 0-255"),
    "malformed_start.txt": (2, "'# start' needs 3 numbers"),
}


def test_every_fixture_has_an_expectation():
    assert sorted(p.name for p in BAD_MAPS.glob("*.txt")) == sorted(EXPECTED_ERRORS)


@pytest.mark.parametrize("name", sorted(EXPECTED_ERRORS))
def test_broken_map_gives_its_one_line_error(name):
    line, problem = EXPECTED_ERRORS[name]
    path = BAD_MAPS / name
    with pytest.raises(MapError) as caught:
        load_map(path)
    error = caught.value
    assert isinstance(error, UserError)
    assert (error.path, error.line) == (str(path), line)
    assert problem in error.problem
    where = f"{path}:{line}" if line else str(path)
    assert str(error) == f"{where}: {error.problem}"
    assert "\n" not in str(error)


def test_course_quirks_are_accepted():
    text = (
        "# header\r\n\r\n\r\n"
        "block  1.0  1.0  0.0   2.0 2.0 3.0  255   0   0\r\n"
        "block 1.5 1.5 0 3 3 2 0 128.0 0\r\n"  # overlaps the first
        "\tboundary 0 0 0 10 10 6\r\n"  # after the blocks
        "block 2 1 0 4 2 3 0 0 255"  # touches the first along x = 2; no final newline
    )
    world_map = parse_map(text)
    assert len(world_map.blocks) == 3
    assert [b.line for b in world_map.blocks] == [4, 5, 7]
    assert world_map.blocks[1].rgb == (0, 128, 0)
    np.testing.assert_array_equal(world_map.boundary.max_m, [10, 10, 6])
    assert world_map.start_enu_m is None and world_map.goal_enu_m is None
    assert world_map.path is None


def test_start_and_goal_comments_are_read():
    world_map = parse_map(
        "boundary 0 0 0 10 10 6\n# start 1 2 3\n#goal 7.5 8 2.25\n# starting here is only a comment\n"
    )
    np.testing.assert_array_equal(world_map.start_enu_m, [1, 2, 3])
    np.testing.assert_array_equal(world_map.goal_enu_m, [7.5, 8, 2.25])


def test_second_start_line_is_an_error():
    with pytest.raises(MapError, match=r"<map>:3: a second '# start' line \(the first is on line 2\)"):
        parse_map("boundary 0 0 0 10 10 6\n# start 1 2 3\n# start 1 2 4\n")


def test_a_block_touching_the_boundary_from_outside_is_outside():
    with pytest.raises(MapError, match="wholly outside"):
        parse_map("boundary 0 0 0 10 10 6\nblock 10 0 0 11 1 1 0 0 0\n")


def test_a_block_partly_outside_is_kept():
    world_map = parse_map("boundary 0 0 0 10 10 6\nblock 9 -1 0 11 1 7 0 0 0\n")
    assert len(world_map.blocks) == 1


def test_missing_file_is_a_map_error(tmp_path: pathlib.Path):
    with pytest.raises(MapError, match="cannot read the map file"):
        load_map(tmp_path / "absent.txt")


def test_binary_file_is_a_map_error(tmp_path: pathlib.Path):
    path = tmp_path / "binary.txt"
    path.write_bytes(b"\xff\xfe\x00boundary")
    with pytest.raises(MapError, match="not UTF-8"):
        load_map(path)


def test_course_map1_and_map4_parse_as_documented():
    maps = {p.name: load_map(p) for p in shared_maps()}
    if "map1.txt" in maps:
        map1 = maps["map1.txt"]
        assert len(map1.blocks) == 8
        np.testing.assert_array_equal(map1.boundary.min_m, [0, -5, 0])
        assert map1.blocks[0].line == 7
    if "map4.txt" in maps:
        map4 = maps["map4.txt"]  # CRLF and no final newline
        assert [b.rgb for b in map4.blocks] == [(0, 255, 0), (0, 0, 255)]
        np.testing.assert_array_equal(map4.boundary.max_m, [45, 35, 6])


@pytest.mark.parametrize("path", shipped_maps(), ids=lambda p: p.name)
def test_shipped_maps_parse_with_start_and_goal(path):
    world_map = load_map(path)
    assert world_map.blocks
    assert world_map.start_enu_m is not None and world_map.goal_enu_m is not None
    assert path.read_text().startswith("#"), "each shipped map opens with a comment saying what it is"
