"""`treehop-gcs map info` on every map, and its one-line errors with exit status 2."""


import pytest

from gcs.cli import main
from tests.conftest import PROJECT_ROOT, SHIPPED_MAPS_DIR, shared_maps, shipped_maps

pytestmark = pytest.mark.unit

BAD_MAPS = sorted((PROJECT_ROOT / "tests" / "fixtures" / "bad_maps").glob("*.txt"))


def run_cli(capsys, *argv):
    code = main(["map", "info", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("path", shipped_maps() + shared_maps(), ids=lambda p: p.name)
def test_info_summarises_every_map(capsys, path):
    code, out, err = run_cli(capsys, path)
    assert (code, err) == (0, "")
    lines = {line.split()[0]: line for line in out.splitlines()}
    assert {"map", "boundary", "obstacles", "margin", "free", "start", "goal"} <= set(lines)
    assert "Monte Carlo, 100000 samples" in lines["free"]
    assert "vehicle box 0.3 x 0.3 x 0.5 m" in lines["margin"]
    if path.parent == SHIPPED_MAPS_DIR:
        assert "clearance" in lines["start"] and "clearance" in lines["goal"] and "distance" in lines


def test_flags_override_the_map_and_give_the_distance(capsys):
    code, out, _ = run_cli(
        capsys, SHIPPED_MAPS_DIR / "open.txt", "--start", "5,5,2", "--goal", "5,9,2", "--margin", "0.3"
    )
    assert code == 0
    assert "start      (5, 5, 2)" in out and "distance   4.00 m" in out
    assert "margin     0.3 m" in out and "(0.45, 0.45, 0.55)" in out


def test_a_start_in_an_obstacle_margin_names_it(capsys):
    code, out, err = run_cli(capsys, SHIPPED_MAPS_DIR / "open.txt", "--start", "10.4,9,2")
    assert code == 2
    assert "start      (10.4, 9, 2)  clearance 0.40 m (obstacle on line 7)" in out
    assert err.count("\n") == 1
    assert "open.txt:7" in err and "clearance 0.4 m" in err and "--margin" in err


def test_a_goal_on_the_boundary_is_reported_as_such(capsys):
    code, _, err = run_cli(capsys, SHIPPED_MAPS_DIR / "open.txt", "--goal", "50,20,3")
    assert code == 2
    assert (
        err
        == "treehop-gcs map info: error: goal (50, 20, 3) is on the map boundary (xmax = 50), "
        "which counts as a collision: move it inside\n"
    )


@pytest.mark.parametrize(
    "argv, problem",
    [(["--start", "1,2"], "--start '1,2' is not three"), (["--margin", "-1"], "margin -1 m is invalid")],
)
def test_bad_flags_are_one_line_errors(capsys, argv, problem):
    code, out, err = run_cli(capsys, SHIPPED_MAPS_DIR / "open.txt", *argv)
    assert (code, out) == (2, "")
    assert err.count("\n") == 1 and problem in err


@pytest.mark.parametrize("path", BAD_MAPS, ids=lambda p: p.name)
def test_broken_maps_exit_2_with_one_line(capsys, path):
    code, out, err = run_cli(capsys, path)
    assert (code, out) == (2, "")
    assert err.startswith(f"treehop-gcs map info: error: {path}")
    assert err.count("\n") == 1
