"""Both command lines: no abbreviated flags, a subcommand's own usage, one error style, --speedup's range."""

import math

import pytest

from autopilot.main import parse_args
from gcs.cli import build_parser, main
from sim.clock import SPEEDUP_MAX, FreeRunningDriver, RealTimeDriver, make_driver, parse_speedup

pytestmark = pytest.mark.unit


def gcs_error(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as exit_info:
        build_parser().parse_args(argv)
    assert exit_info.value.code == 2
    return capsys.readouterr().err


def test_a_prefix_of_a_flag_is_not_the_flag(capsys) -> None:
    err = gcs_error(["fly", "maps/open.txt", "--speed", "10"], capsys)
    assert err.splitlines()[0].startswith("usage: treehop-gcs fly ")
    assert err.splitlines()[-1] == "treehop-gcs fly: error: unrecognized arguments: --speed 10"


def test_an_unknown_flag_of_a_nested_subcommand_shows_that_subcommands_usage(capsys) -> None:
    err = gcs_error(["map", "info", "maps/open.txt", "--bogus"], capsys)
    assert err.startswith("usage: treehop-gcs map info ")
    assert err.splitlines()[-1] == "treehop-gcs map info: error: unrecognized arguments: --bogus"


def test_a_plan_option_needs_its_whole_name(capsys) -> None:
    err = gcs_error(["plan", "maps/open.txt", "--out", "x"], capsys)
    assert err.splitlines()[-1].startswith("treehop-gcs plan: error: ")


def test_a_users_mistake_is_one_line_in_the_subcommands_style(capsys, tmp_path) -> None:
    assert main(["map", "info", str(tmp_path / "missing.txt")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("treehop-gcs map info: error: ") and err.count("\n") == 1


def test_the_autopilot_takes_no_abbreviations_either(capsys) -> None:
    with pytest.raises(SystemExit):
        parse_args(["--map", "maps/open.txt", "--speed", "10"])
    assert capsys.readouterr().err.splitlines()[-1] == "treehop-autopilot: error: unrecognized arguments: --speed 10"


@pytest.mark.parametrize("text", ["1e9", "0", "-1", "nan", "inf", "fast"])
def test_a_speedup_that_cannot_be_kept_is_refused_with_the_alternative(text: str, capsys) -> None:
    with pytest.raises(SystemExit):
        parse_args(["--map", "maps/open.txt", "--speedup", text])
    err = capsys.readouterr().err.splitlines()[-1]
    assert err.startswith(f"treehop-autopilot: error: argument --speedup: --speedup {text!r}") and "or max" in err


def test_speedup_max_runs_free_and_a_factor_keeps_a_schedule() -> None:
    assert parse_speedup("max") == SPEEDUP_MAX == math.inf
    assert isinstance(make_driver(parse_speedup("max")), FreeRunningDriver)
    driver = make_driver(parse_speedup("20"))
    assert isinstance(driver, RealTimeDriver) and driver.speedup == 20.0
    assert parse_args(["--map", "m", "--speedup", "max"]).speedup == math.inf
