"""The battery monitor: what PX4's lib/battery makes of the pack it measures (pure).

    monitor = BatteryMonitor(BatteryPack(vehicle.battery), params, hover_cmd=vehicle.hover_cmd)
    event = monitor.update(sim.rotor_output, dt_s, failure, now_us)   # a warning's STATUSTEXT, or None
    monitor.state -> BatteryState(voltage_v, current_a, consumed_mah, remaining_frac, warning, cells)

It measures the simulated pack (sim/quadrotor/battery.py): voltage, current and the charge drawn,
so the remaining charge is the coulomb count of a pack whose capacity is known (PX4's
BAT_CAPACITY). The warning level follows PX4: LOW below BAT_LOW_THR, CRITICAL below
BAT_CRIT_THR, EMERGENCY below BAT_EMERGEN_THR, and it only ever rises, each rise said once
(PX4's commander: "Low battery level! Return advised", ...). SIM_BAT_DRAIN and SIM_BAT_MIN_PCT
speed the drain up and floor it. An injected battery failure changes what is measured, as
PX4's battery simulator does: OFF reads an empty pack (the empty cell voltage, nothing left),
WRONG a charge just below BAT_CRIT_THR; its clearing starts the warning afresh.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.types import Event, ParamReader
from sim.mavlink import FailureType, MavBatteryChargeState, MavSeverity
from sim.quadrotor import BatteryPack

_WRONG_BELOW_FRAC = 0.01
"""A WRONG battery reads this much below BAT_CRIT_THR."""
_LEVELS = (
    ("BAT_EMERGEN_THR", MavBatteryChargeState.EMERGENCY),
    ("BAT_CRIT_THR", MavBatteryChargeState.CRITICAL),
    ("BAT_LOW_THR", MavBatteryChargeState.LOW),
)
WARNINGS = {
    MavBatteryChargeState.LOW: (MavSeverity.WARNING, "Low battery level! Return advised"),
    MavBatteryChargeState.CRITICAL: (MavSeverity.CRITICAL, "Critical battery level! Landing advised"),
    MavBatteryChargeState.EMERGENCY: (MavSeverity.EMERGENCY, "Dangerous battery level! Landing advised"),
}


@dataclass(frozen=True, slots=True)
class BatteryState:
    voltage_v: float
    current_a: float
    consumed_mah: float
    remaining_frac: float
    warning: MavBatteryChargeState = MavBatteryChargeState.OK
    cells: int = 1


class BatteryMonitor:
    def __init__(self, pack: BatteryPack, params: ParamReader, hover_cmd: float) -> None:
        self._pack = pack
        self._params = params
        spec = pack.spec
        self._hover_current_a = spec.idle_current_a + 4 * spec.motor_current_max_a * hover_cmd ** 1.5
        self._failure = FailureType.OK
        self.reset()

    def reset(self) -> None:
        self._pack.reset()
        self._warning = MavBatteryChargeState.OK
        self.state = self._measure()

    def update(self, rotor_output: tuple[float, ...], dt_s: float, failure: FailureType, now_us: int) -> Event | None:
        """Draw dt_s of the rotors' current; the event of a warning level reached, else None."""
        drain_s = self._params.get("SIM_BAT_DRAIN")
        scale = 1.0 if drain_s <= 0.0 else self._pack.spec.capacity_mah * 3.6 / (self._hover_current_a * drain_s)
        self._pack.update(rotor_output, dt_s, scale, self._params.get("SIM_BAT_MIN_PCT") / 100.0)
        if failure is not self._failure:
            self._failure = failure
            if failure is FailureType.OK:
                self._warning = MavBatteryChargeState.OK
        self.state = self._measure()
        level = self._level(self.state.remaining_frac)
        if level <= self._warning:
            return None
        self._warning = level
        self.state = self._measure()
        severity, text = WARNINGS[level]
        return Event(now_us, severity, text)

    def _measure(self) -> BatteryState:
        pack, spec = self._pack.state, self._pack.spec
        voltage_v, remaining = pack.voltage_v, pack.soc
        if self._failure is FailureType.OFF:
            voltage_v, remaining = spec.cells * spec.empty_cell_v, 0.0
        elif self._failure is FailureType.WRONG:
            remaining = min(remaining, self._params.get("BAT_CRIT_THR") - _WRONG_BELOW_FRAC)
        return BatteryState(voltage_v, pack.current_a, pack.consumed_mah, remaining, self._warning, spec.cells)

    def _level(self, remaining_frac: float) -> MavBatteryChargeState:
        for name, level in _LEVELS:
            if remaining_frac < self._params.get(name):
                return level
        return MavBatteryChargeState.OK
