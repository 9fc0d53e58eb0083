"""The parameter table and store: names, ranges, refusals that change nothing, vehicle defaults."""

import dataclasses
import math

import pytest

from autopilot.params import PARAMS, ParamError, ParamSpec, ParamStore, ParamType, float_param
from sim.errors import UserError
from sim.quadrotor import load_vehicle

pytestmark = pytest.mark.unit


def test_every_name_fits_mavlink_and_is_unique():
    names = [spec.name for spec in PARAMS]
    assert len(names) == len(set(names))
    assert all(len(name) <= 16 for name in names)


def test_px4_names_are_used_for_px4_quantities():
    store = ParamStore.default()
    for name in ("MPC_XY_P", "MPC_Z_P", "MPC_XY_VEL_P_ACC", "MPC_Z_VEL_I_ACC", "MPC_XY_VEL_MAX",
                 "MPC_TILTMAX_AIR", "MC_ROLLRATE_P", "MC_PITCHRATE_D", "MC_YAWRATE_I", "MC_ROLL_P"):
        assert name in store
    assert store.spec("MPC_TILTMAX_AIR").unit == "deg" and store.get("MPC_TILTMAX_AIR") == 45.0
    assert store.spec("TH_GAIN_PRESET").type is ParamType.INT32


def test_a_spec_refuses_a_long_name_or_a_default_out_of_range():
    with pytest.raises(ValueError, match="16"):
        float_param("A_NAME_THAT_IS_TOO_LONG", 1.0, 0.0, 2.0, "", "")
    with pytest.raises(ValueError, match="outside"):
        float_param("TH_X", 3.0, 0.0, 2.0, "", "")


@pytest.mark.parametrize("name, value, reason", [
    ("MPC_XY_P", 100.0, "outside"),
    ("MPC_XY_P", -0.1, "outside"),
    ("MPC_XY_P", math.nan, "not a finite"),
    ("MPC_XY_P", math.inf, "not a finite"),
    ("MPC_XY_P", "0.5", "not a number"),
    ("MPC_XY_P", True, "not a number"),
    ("TH_GAIN_PRESET", 0.5, "not an integer"),
    ("TH_GAIN_PRESET", 7, "outside"),
    ("NO_SUCH_PARAM", 1.0, "unknown"),
])
def test_bad_values_are_refused_with_the_reason_and_change_nothing(name, value, reason):
    store = ParamStore.default()
    before, version = store.items(), store.version
    with pytest.raises(ParamError, match=reason):
        store.set(name, value)
    assert store.items() == before and store.version == version


def test_accepted_changes_bump_the_version():
    store = ParamStore.default()
    assert store.set("MPC_XY_P", 1.2) == 1.2
    assert store.set("TH_GAIN_PRESET", 1.0) == 1 and isinstance(store.get("TH_GAIN_PRESET"), int)
    store.set("MPC_XY_P", 1.2)  # no change: the version stays
    assert store.version == 2


def test_indices_are_stable_and_lookups_agree():
    a, b = ParamStore.default(), ParamStore.default()
    assert a.names() == b.names() and a.count == len(PARAMS)
    for i, name in enumerate(a.names()):
        assert a.index_of(name) == i and a.spec_at(i).name == name
    with pytest.raises(ParamError):
        a.spec_at(a.count)


def test_set_many_is_all_or_nothing():
    store = ParamStore.default()
    with pytest.raises(ParamError, match="MPC_Z_P"):
        store.set_many({"MPC_XY_P": 2.0, "MPC_Z_P": -5.0})
    assert store.get("MPC_XY_P") == ParamStore.default().get("MPC_XY_P")


def test_duplicate_names_are_refused():
    spec = ParamSpec("TH_DUP", ParamType.FLOAT, 0.0, 0.0, 1.0, "", "")
    with pytest.raises(ValueError, match="TH_DUP"):
        ParamStore([spec, spec])


@pytest.mark.parametrize("preset", ["x500", "tello"])
def test_a_vehicle_preset_supplies_its_own_defaults(preset):
    vehicle = load_vehicle(preset)
    store = ParamStore.default(vehicle)
    assert vehicle.param_defaults
    for name, value in vehicle.param_defaults:
        assert store.get(name) == value and store.spec(name).default == value
    own = {name for name, _ in vehicle.param_defaults}
    generic = ParamStore.default()
    assert all(value == generic.get(name) for name, value in store.items() if name not in own)


def test_a_bad_preset_default_is_a_user_error():

    bad = dataclasses.replace(load_vehicle("x500"), param_defaults=(("MC_ROLLRATE_P", 99.0),))
    with pytest.raises(UserError, match="x500.*MC_ROLLRATE_P"):
        ParamStore.default(bad)
    unknown = dataclasses.replace(bad, param_defaults=(("NOPE", 1.0),))
    with pytest.raises(UserError, match="NOPE"):
        ParamStore.default(unknown)


def test_the_simulation_table_has_ardupilots_wind_defaults_and_refuses_bad_values():
    store = ParamStore.default()
    assert [store.get(n) for n in ("SIM_WIND_SPD", "SIM_WIND_DIR", "SIM_WIND_DIR_Z", "SIM_WIND_TURB")] == [
        0.0, 180.0, 0.0, 0.0]
    assert store.get("TH_SENS_NOISE") == 1.0 and store.spec("SIM_WIND_SPD").unit == "m/s"
    for name, bad, reason in [("SIM_WIND_SPD", -1.0, "outside"), ("SIM_WIND_SPD", float("nan"), "finite"),
                              ("SIM_WIND_TURB", 10.5, "outside"), ("SIM_WIND_DIR_Z", 91.0, "outside"),
                              ("TH_SENS_NOISE", -0.1, "outside")]:
        version = store.version
        with pytest.raises(ParamError, match=reason):
            store.set(name, bad)
        assert store.version == version
    store.set("SIM_WIND_SPD", 5.0)
    assert store.get("SIM_WIND_SPD") == 5.0
