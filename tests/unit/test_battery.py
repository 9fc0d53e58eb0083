"""The battery: the pack's discharge under the rotors' current (sim/quadrotor/battery.py) and PX4's battery
monitor on it (warning levels, SIM_BAT_DRAIN / SIM_BAT_MIN_PCT, an injected battery failure)."""

import pathlib

import pytest

from autopilot.params import ParamStore
from autopilot.telemetry.battery import BatteryMonitor
from sim.errors import UserError
from sim.mavlink import FailureType, MavBatteryChargeState, MavSeverity
from sim.quadrotor import BatteryPack, load_vehicle
from sim.quadrotor.battery import battery_spec_from_table

pytestmark = pytest.mark.unit

TELLO = load_vehicle("tello")
X500 = load_vehicle("x500")
DT_S = 0.02  # the commander's tick, where the vehicle draws the battery


def hover(vehicle):
    return (vehicle.hover_cmd,) * 4


def monitor_for(vehicle, **params):
    store = ParamStore.default(vehicle)
    store.set_many(params)
    return BatteryMonitor(BatteryPack(vehicle.battery), store, vehicle.hover_cmd), store


def test_the_open_circuit_curve_is_interpolated_per_cell_times_the_cells():
    spec = X500.battery
    assert spec.cells == 4
    assert spec.open_circuit_v(1.0) == pytest.approx(4 * 4.2)
    assert spec.open_circuit_v(0.5) == pytest.approx(4 * 3.82)
    assert spec.open_circuit_v(0.25) == pytest.approx(4 * 3.75)  # halfway between 3.73 and 3.77
    assert spec.open_circuit_v(0.0) == pytest.approx(4 * 3.27) == spec.open_circuit_v(-0.1)


@pytest.mark.parametrize("vehicle, hover_a, minutes", [(TELLO, 5.11, 12.9), (X500, 16.66, 18.0)])
def test_hover_draws_the_presets_current_and_lasts_its_flight_time(vehicle, hover_a, minutes):
    pack = BatteryPack(vehicle.battery)
    steps = 0
    while pack.state.soc > 0.0:
        pack.update(hover(vehicle), 1.0)
        steps += 1
    assert pack.state.current_a == pytest.approx(hover_a, abs=0.01)
    assert steps / 60.0 == pytest.approx(minutes, abs=0.05)
    assert pack.state.consumed_mah == pytest.approx(vehicle.battery.capacity_mah)


def test_the_voltage_sags_by_current_times_resistance_and_recovers_at_rest():
    pack, spec = BatteryPack(X500.battery), X500.battery
    pack.update(hover(X500), DT_S)
    loaded = pack.state
    sag_v = spec.open_circuit_v(loaded.soc) - loaded.voltage_v
    assert sag_v == pytest.approx(loaded.current_a * spec.internal_resistance_ohm * 4)
    assert 0.3 < sag_v < 0.4
    pack.update((1.0,) * 4, DT_S)
    assert spec.open_circuit_v(pack.state.soc) - pack.state.voltage_v > 0.75  # full throttle: 37.7 A
    pack.update((0.0,) * 4, DT_S)
    rest = pack.state
    assert rest.current_a == spec.idle_current_a
    assert rest.voltage_v > loaded.voltage_v


def test_sim_bat_drain_empties_a_hovering_pack_in_that_time_and_sim_bat_min_pct_floors_it():
    monitor, store = monitor_for(TELLO, SIM_BAT_DRAIN=20.0)
    for _ in range(int(10.0 / DT_S)):
        monitor.update(hover(TELLO), DT_S, FailureType.OK, 0)
    assert monitor.state.remaining_frac == pytest.approx(0.5, abs=0.01)
    assert monitor.state.current_a == pytest.approx(5.11, abs=0.01)  # the current drawn is the real one
    store.set("SIM_BAT_MIN_PCT", 40.0)
    for _ in range(int(10.0 / DT_S)):
        monitor.update(hover(TELLO), DT_S, FailureType.OK, 0)
    assert monitor.state.remaining_frac == pytest.approx(0.4)


def test_warnings_rise_through_low_critical_emergency_once_each_with_px4s_texts():
    monitor, _ = monitor_for(TELLO, SIM_BAT_DRAIN=10.0)
    events, levels = [], []
    for step in range(int(10.0 / DT_S)):
        event = monitor.update(hover(TELLO), DT_S, FailureType.OK, step * 20_000)
        if event is not None:
            events.append((round(event.time_us / 1e6, 2), event.severity, event.text))
        levels.append(monitor.state.warning)
    assert [(severity, text) for _, severity, text in events] == [
        (MavSeverity.WARNING, "Low battery level! Return advised"),
        (MavSeverity.CRITICAL, "Critical battery level! Landing advised"),
        (MavSeverity.EMERGENCY, "Dangerous battery level! Landing advised"),
    ]
    # 10 s drains 100 %: below 15 % at 8.5 s, 7 % at 9.3 s, 5 % at 9.5 s
    assert [t for t, _, _ in events] == pytest.approx([8.5, 9.3, 9.5], abs=0.03)
    assert levels == sorted(levels) and levels[-1] is MavBatteryChargeState.EMERGENCY


def test_the_warning_never_falls_back_when_the_charge_reads_higher():
    monitor, store = monitor_for(TELLO, SIM_BAT_DRAIN=10.0)
    for _ in range(int(8.7 / DT_S)):
        monitor.update(hover(TELLO), DT_S, FailureType.OK, 0)
    assert monitor.state.warning is MavBatteryChargeState.LOW
    store.set("BAT_LOW_THR", 0.12)  # now above the threshold again
    assert monitor.update(hover(TELLO), DT_S, FailureType.OK, 0) is None
    assert monitor.state.warning is MavBatteryChargeState.LOW


def test_an_injected_battery_failure_reads_empty_or_just_below_critical_and_clears():
    monitor, _ = monitor_for(X500)
    event = monitor.update(hover(X500), DT_S, FailureType.OFF, 0)
    assert event is not None and event.severity is MavSeverity.EMERGENCY
    assert monitor.state.remaining_frac == 0.0 and monitor.state.voltage_v == pytest.approx(4 * 3.27)
    assert monitor.update(hover(X500), DT_S, FailureType.OK, 0) is None
    assert monitor.state.warning is MavBatteryChargeState.OK and monitor.state.remaining_frac > 0.99
    event = monitor.update(hover(X500), DT_S, FailureType.WRONG, 0)
    assert event is not None and event.text == "Critical battery level! Landing advised"
    assert monitor.state.remaining_frac == pytest.approx(0.06)


@pytest.mark.parametrize("change, problem", [
    ({"cells": 0}, "cells"), ({"cells": 2.5}, "cells"), ({"capacity_mah": 0.0}, "capacity"),
    ({"ocv_curve": [[0.0, 3.3], [0.5, 3.8]]}, "ocv_curve"), ({"ocv_curve": [[0.0, 3.3], [0.0, 3.5], [1.0, 4.2]]},
                                                              "ocv_curve"),
    ({"idle_current_a": -1.0}, "currents"), ({"motor_current_max_a": "lots"}, "motor_current_max_a"),
])
def test_a_bad_battery_table_names_the_file_and_the_problem(change, problem):
    table = {"cells": 3, "capacity_mah": 5000.0, "internal_resistance_ohm": 0.01, "idle_current_a": 0.3,
             "motor_current_max_a": 5.0, "ocv_curve": [[0.0, 3.3], [1.0, 4.2]]}
    table.update(change)
    with pytest.raises(UserError, match=f"bad.toml: \\[battery\\].*{problem}"):
        battery_spec_from_table(table, pathlib.Path("bad.toml"))
