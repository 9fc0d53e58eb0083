"""QGC .params files: round trip, QGC's leniency (any whitespace, unknown names), and atomic refusal."""

import pytest

from autopilot.params import ParamStore, apply_params_text, format_params, load_params_file, save_params_file
from sim.errors import UserError

pytestmark = pytest.mark.unit


def test_round_trip_through_a_file_restores_every_value(tmp_path):
    store = ParamStore.default()
    store.set("MPC_XY_P", 0.949999988079071)
    store.set("MC_ROLLRATE_D", 0.123456789)
    store.set("TH_GAIN_PRESET", 1)
    path = tmp_path / "vehicle.params"
    save_params_file(store, path)
    fresh = ParamStore.default()
    result = load_params_file(fresh, path)
    assert fresh.items() == store.items()
    assert set(result.applied) == set(store.names()) and not result.unknown


def test_the_file_is_tab_separated_with_mav_param_types():
    lines = [line for line in format_params(ParamStore.default(), 1, 1).splitlines() if not line.startswith("#")]
    fields = {line.split("\t")[2]: line.split("\t") for line in lines}
    assert fields["MPC_XY_P"][0:2] == ["1", "1"] and fields["MPC_XY_P"][4] == "9"
    assert fields["TH_GAIN_PRESET"] == ["1", "1", "TH_GAIN_PRESET", "0", "6"]


def test_loading_accepts_spaces_skips_comments_and_reports_unknown_and_mistyped():
    store = ParamStore.default()
    text = (
        "# # Vehicle-Id Component-Id Name Value Type\n1 1 MPC_XY_P 1.5 9\n1 1 SYS_AUTOSTART 4001 6\n1 1 MPC_Z_P 2 6\n"
    )
    result = apply_params_text(store, text)
    assert store.get("MPC_XY_P") == 1.5
    assert result.applied == ("MPC_XY_P",) and result.unknown == ("SYS_AUTOSTART",)
    assert result.type_mismatch == ("MPC_Z_P",) and store.get("MPC_Z_P") == ParamStore.default().get("MPC_Z_P")


@pytest.mark.parametrize("bad_line, problem", [
    ("1\t1\tMPC_Z_P\t99\t9", r"x.params:3: MPC_Z_P: 99"),
    ("1\t1\tMPC_Z_P\tfast\t9", r"x.params:3:"),
    ("1\t1\tMPC_Z_P", r"x.params:3: expected"),
])
def test_a_bad_line_is_a_user_error_naming_it_and_nothing_is_applied(tmp_path, bad_line, problem):
    path = tmp_path / "x.params"
    path.write_text(f"# header\n1\t1\tMPC_XY_P\t1.5\t9\n{bad_line}\n")
    store = ParamStore.default()
    with pytest.raises(UserError, match=problem):
        load_params_file(store, path)
    assert store.items() == ParamStore.default().items()


def test_a_missing_file_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="cannot read"):
        load_params_file(ParamStore.default(), tmp_path / "absent.params")
