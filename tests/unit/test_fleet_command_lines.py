"""Several vehicles on the command lines: each mistake is one line and exit status 2, before any port opens;
each vehicle's lines are told apart."""

import io

import pytest

from autopilot.main import main as autopilot_main
from autopilot.main import parse_args
from gcs.cli import main
from gcs.fleet.flight import VehicleLines
from tests.conftest import SHIPPED_MAPS_DIR

pytestmark = pytest.mark.unit

CROSSING = str(SHIPPED_MAPS_DIR / "fleet" / "crossing.txt")


@pytest.mark.parametrize(("argv", "problem"), [
    (["fly", CROSSING, "--vehicles", "2"], "add --spawn-autopilot"),
    (["fly", CROSSING, "--vehicles", "2", "--spawn-autopilot", "--mode", "mission"], "drop --mode mission"),
    (["fly", CROSSING, "--vehicles", "2", "--spawn-autopilot", "--connect", "udpin:0.0.0.0:14550"],
     "--connect is for one vehicle"),
    (["fly", CROSSING, "--vehicles", "2", "--spawn-autopilot", "--instance", "199"], "must be within 0..199"),
    (["fly", CROSSING, "--vehicles", "3", "--spawn-autopilot", "--start", "2,2,1.5", "--start", "2,14,1.5"],
     "2 --start points for 3 vehicles"),
    (["fly", CROSSING, "--vehicles", "3", "--spawn-autopilot"], "no '# start 2 X Y Z' line for vehicle 2"),
    (["plan", CROSSING, "--goal", "14,14,1.5", "--goal", "14,2,1.5"], "--goal given 2 times"),
])
def test_a_fleet_mistake_is_one_line_and_status_2(argv, problem, capsys, tmp_path) -> None:
    assert main([*argv, "--run-dir" if argv[0] == "fly" else "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert problem in err and err.count("\n") == 1, err
    assert not list(tmp_path.iterdir())  # nothing written, nothing started


@pytest.mark.parametrize(("argv", "problem"), [
    (["--vehicles", "0"], "--vehicles 0: must be in [1, 20]"),
    (["--vehicles", "2", "--instance", "199"], "--instance 199: must be in [0, 198]"),
])
def test_the_autopilots_vehicle_count_and_instances_are_checked(argv, problem, capsys) -> None:
    with pytest.raises(SystemExit):
        parse_args(argv)
    assert problem in capsys.readouterr().err


def test_the_autopilot_refuses_starts_that_do_not_match_the_vehicles(capsys) -> None:
    assert autopilot_main(["--map", CROSSING, "--vehicles", "3", "--start", "2,2,1.5", "--start", "2,14,1.5"]) == 2
    assert "2 --start points for 3 vehicles" in capsys.readouterr().err
    assert autopilot_main(["--map", CROSSING, "--vehicles", "2", "--start", "2,2,1.5", "--start", "2.2,2,1.5"]) == 2
    assert "closer than" in capsys.readouterr().err


def test_each_vehicles_lines_are_led_by_its_number() -> None:
    out = io.StringIO()
    lines = VehicleLines(1, out)
    lines.write("armed, taking off to 1.50 m\n")
    lines.write("offboard 2.0 s   goal 3.00 m\nlanded and disarmed\n")
    assert not lines.isatty()
    assert out.getvalue().splitlines() == ["vehicle 1: armed, taking off to 1.50 m",
                                           "vehicle 1: offboard 2.0 s   goal 3.00 m", "vehicle 1: landed and disarmed"]
