"""The flight battery: a LiPo pack discharged by the current the rotors and the avionics draw (pure).

    pack = BatteryPack(vehicle.battery)
    pack.update(sim.rotor_output, dt_s, drain_scale=1.0, min_soc=0.0)
    pack.state -> PackState(voltage_v, current_a, consumed_mah, soc)

Current: the avionics' idle current plus, per rotor, `motor_current_max_a` times its normalised
thrust to the power 1.5 (momentum theory: induced power grows with thrust^1.5; PX4's battery
simulator scales SIM_BAT_I_MOT the same way). The charge drawn is counted (times drain_scale, so
tests reach a low battery in seconds, as PX4's SIM_BAT_DRAIN does) and never below min_soc of
the capacity (PX4's SIM_BAT_MIN_PCT). Terminal voltage: the open-circuit voltage of the state of
charge (the preset's per-cell curve, interpolated linearly) less the current times the internal
resistance, per cell, times the cells in series: it sags under load and recovers at rest.
"""

from __future__ import annotations

import itertools
import math
import pathlib
from dataclasses import dataclass

from sim.errors import UserError

THRUST_CURRENT_EXPONENT = 1.5


@dataclass(frozen=True, slots=True)
class BatterySpec:
    """A pack: cells in series, capacity (mAh), internal resistance per cell (ohm), the open-circuit
    voltage per cell over the state of charge ((soc, V), soc rising from 0 to 1), and its load."""

    cells: int
    capacity_mah: float
    internal_resistance_ohm: float
    ocv_curve: tuple[tuple[float, float], ...]
    idle_current_a: float
    motor_current_max_a: float

    def open_circuit_v(self, soc: float) -> float:
        """The pack's open-circuit voltage at a state of charge in [0, 1]."""
        curve = self.ocv_curve
        soc = min(1.0, max(0.0, soc))
        for (s0, v0), (s1, v1) in itertools.pairwise(curve):
            if soc <= s1:
                return self.cells * (v0 + (v1 - v0) * (soc - s0) / (s1 - s0))
        return self.cells * curve[-1][1]

    @property
    def empty_cell_v(self) -> float:
        return self.ocv_curve[0][1]


GENERIC_BATTERY = BatterySpec(3, 5000.0, 0.01, ((0.0, 3.5), (1.0, 4.2)), 0.3, 5.0)
"""A preset without a [battery] table: a 3S 5 Ah pack with a straight-line curve."""


@dataclass(frozen=True, slots=True)
class PackState:
    voltage_v: float
    current_a: float
    consumed_mah: float
    soc: float


class BatteryPack:
    def __init__(self, spec: BatterySpec) -> None:
        self.spec = spec
        self.reset()

    def reset(self) -> None:
        self._consumed_mah = 0.0
        self._current_a = self.spec.idle_current_a

    def update(self, rotor_output: tuple[float, ...], dt_s: float, drain_scale: float = 1.0,
               min_soc: float = 0.0) -> None:
        s = self.spec
        self._current_a = s.idle_current_a + s.motor_current_max_a * sum(
            max(0.0, u) ** THRUST_CURRENT_EXPONENT for u in rotor_output)
        drawn_mah = self._consumed_mah + self._current_a * dt_s / 3.6 * drain_scale
        self._consumed_mah = min(drawn_mah, max(self._consumed_mah, s.capacity_mah * (1.0 - min_soc)))

    @property
    def state(self) -> PackState:
        s = self.spec
        soc = max(0.0, 1.0 - self._consumed_mah / s.capacity_mah)
        voltage = s.open_circuit_v(soc) - self._current_a * s.internal_resistance_ohm * s.cells
        return PackState(voltage, self._current_a, self._consumed_mah, soc)


def battery_spec_from_table(table: dict, path: pathlib.Path) -> BatterySpec:
    """The preset's [battery] table; UserError naming the file and the key."""
    try:
        cells = table["cells"]
        numbers = {key: float(table[key]) for key in ("capacity_mah", "internal_resistance_ohm", "idle_current_a",
                                                      "motor_current_max_a")}
        curve = tuple((float(s), float(v)) for s, v in table["ocv_curve"])
    except (KeyError, TypeError, ValueError) as exc:
        raise UserError(f"{path}: [battery] needs cells, capacity_mah, internal_resistance_ohm, idle_current_a, "
                        f"motor_current_max_a and ocv_curve [[soc, V], ...] ({exc})") from None
    if not isinstance(cells, int) or isinstance(cells, bool) or not 1 <= cells <= 16:
        raise UserError(f"{path}: [battery] cells = {cells!r}: must be a whole number of cells, 1-16")
    if not all(math.isfinite(v) and v >= 0.0 for v in numbers.values()) or numbers["capacity_mah"] <= 0.0:
        raise UserError(f"{path}: [battery] capacity must be positive, resistance and currents zero or positive")
    socs = [s for s, _ in curve]
    if len(curve) < 2 or socs[0] != 0.0 or socs[-1] != 1.0 or any(b <= a for a, b in itertools.pairwise(socs)):
        raise UserError(f"{path}: [battery] ocv_curve must rise in state of charge from 0 to 1")
    if not all(math.isfinite(v) and v > 0.0 for _, v in curve):
        raise UserError(f"{path}: [battery] ocv_curve voltages must be positive")
    return BatterySpec(cells, numbers["capacity_mah"], numbers["internal_resistance_ohm"], curve,
                       numbers["idle_current_a"], numbers["motor_current_max_a"])
