"""The sweep config: every combination in a fixed order, and each mistake named by file, line and key."""

import pathlib

import pytest

from sim.environment import WindSetting
from sim.errors import UserError
from sweep.cli import main
from sweep.config import load_sweep

pytestmark = pytest.mark.unit

MAPS = pathlib.Path(__file__).resolve().parents[2] / "maps"


def write(tmp_path: pathlib.Path, text: str) -> pathlib.Path:
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    return path


def good(extra: str = "") -> str:
    return f'[sweep]\nmaps = ["{MAPS}/window.txt", "{MAPS}/slot.txt"]\nseeds = {{ first = 3, count = 2 }}\n' + extra


def test_every_combination_in_a_fixed_order(tmp_path):
    config = load_sweep(write(tmp_path, good('modes = ["mission", "offboard"]\nwind = ["0,180", "3,270,0.5"]\n'
                                             '[planner]\nmargins_m = [0.4, 0.6]\niterations = [200]\n')))
    jobs = config.jobs
    assert len(jobs) == 2 * 2 * 2 * 2 * 2
    assert [job.index for job in jobs] == list(range(32))
    assert {(j.map_label.rsplit("/", 1)[-1], j.seed, j.mode, j.wind, j.margin_m) for j in jobs} == {
        (m, s, mode, w, margin) for m in ("window.txt", "slot.txt") for s in (3, 4) for mode in ("mission", "offboard")
        for w in (WindSetting(0.0, 180.0, 0.0), WindSetting(3.0, 270.0, 0.5)) for margin in (0.4, 0.6)}
    assert jobs[0].map_label.endswith("window.txt") and jobs[-1].map_label.endswith("slot.txt")
    assert (jobs[0].seed, jobs[1].seed) == (3, 3) and jobs[0].margin_m != jobs[1].margin_m  # the last varies fastest
    assert all(job.iterations == 200 and job.vmax_mps == 2.0 and job.planner == "best" for job in jobs)
    assert pathlib.Path(jobs[0].map_path).is_absolute()
    assert config.describe() == "32 flights (2 maps x 2 seeds x 2 modes x 2 wind x 2 margins_m)"


def test_maps_are_found_beside_the_config(tmp_path):
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "m.txt").write_text((MAPS / "window.txt").read_text())
    config = load_sweep(write(tmp_path, '[sweep]\nmaps = ["maps/m.txt"]\nseeds = [0]\n'))
    assert config.jobs[0].map_path == str(tmp_path / "maps" / "m.txt") and config.jobs[0].map_label == "maps/m.txt"


@pytest.mark.parametrize(("text", "expected"), [
    (good("speeds_mps = [2.0, -1.0]\n"), ":4: sweep.speeds_mps[1]: -1.0 must be a positive number"),
    (good('modes = ["mission", "hover"]\n'), ":4: sweep.modes[1]: 'hover' is not one of mission, offboard"),
    (good('wind = ["3,west"]\n'), ":4: sweep.wind[0]: '3,west': expected SPEED,DIR[,TURB]"),
    (good("colour = 3\n"), ":4: sweep.colour: unknown key: [sweep] takes maps, seeds"),
    (good("[planner]\nnames = [\"rrt\"]\n"), ":5: planner.names[0]: 'rrt' is not one of paper, best"),
    (good("[planner]\niterations = [0]\n"), ":5: planner.iterations[0]: 0 must be at least 1"),
    (good("[planner]\nmargins_m = 0.5\n"), ":5: planner.margins_m: expected a non-empty list, got 0.5"),
    (good("[planner]\nmargins_m = [true]\n"), ":5: planner.margins_m[0]: expected a float, got True"),
    (good("[extra]\n"), ":4: extra: unknown table or key 'extra'"),
    ('[sweep]\nseeds = [0]\n', ":1: sweep.maps: missing"),
    (f'[sweep]\nmaps = ["{MAPS}/window.txt"]\n', ":1: sweep.seeds: missing"),
    (f'[sweep]\nmaps = ["{MAPS}/window.txt"]\nseeds = {{ first = -1, count = 2 }}\n', ":3: sweep.seeds: first must"),
    (f'[sweep]\nmaps = ["{MAPS}/window.txt", "nowhere.txt"]\nseeds = [0]\n', ":2: sweep.maps[1]: nowhere.txt: "),
    (f'[sweep]\nmaps = ["{MAPS}/course/map1.txt"]\nseeds = [0]\n', ":2: sweep.maps[0]: "),
    ("[sweep]\nmaps = [\n", ":2: not valid TOML"),
    (good("[planner]\nmargins_m = [0.5, 3.0]\n"), ":5: planner.margins_m[1]: 3 m on "),
])
def test_a_mistake_names_the_line_and_the_key(tmp_path, text, expected):
    path = write(tmp_path, text)
    with pytest.raises(UserError) as caught:
        load_sweep(path)
    message = str(caught.value)
    assert message.startswith(f"{path}{expected}"), message
    assert "\n" not in message


def test_a_map_without_a_goal_says_so(tmp_path):
    path = write(tmp_path, f'[sweep]\nmaps = ["{MAPS}/course/map1.txt"]\nseeds = [0]\n')
    with pytest.raises(UserError, match="start"):
        load_sweep(path)


def test_the_command_exits_2_with_one_line_and_runs_nothing(tmp_path, capsys):
    path = write(tmp_path, good("speeds_mps = [0]\n"))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"treehop-gcs sweep: error: {path}:4: sweep.speeds_mps[0]: 0 must be a positive number"]
    assert not out.exists()


def test_workers_and_cluster_together_are_refused(tmp_path, capsys):
    assert main(["sweep", str(write(tmp_path, good())), "--workers", "2", "--cluster", "tcp://127.0.0.1:1"]) == 2
    assert "give one of them" in capsys.readouterr().err
