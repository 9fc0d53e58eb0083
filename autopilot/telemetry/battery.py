"""A simple simulated battery: charge drawn in proportion to the rotor commands (pure).

Enough for BATTERY_STATUS and SYS_STATUS to show plausible, falling values: a 3S LiPo whose
current is the hover current scaled by the mean squared rotor command (thrust grows with the
square of rotor speed), and whose voltage falls linearly from full to empty with the charge.
"""

from dataclasses import dataclass

_CELLS = 3
_CELL_FULL_V = 4.2
_CELL_EMPTY_V = 3.5
_IDLE_CURRENT_A = 0.3


@dataclass(frozen=True, slots=True)
class BatteryState:
    voltage_v: float
    current_a: float
    consumed_mah: float
    remaining_frac: float


class BatteryModel:
    """Integrates the current drawn by the motors; `update(rotor_cmd, dt_s)`, `state`, `reset()`."""

    def __init__(self, capacity_mah: float = 5000.0, hover_current_a: float = 12.0, hover_cmd: float = 0.5) -> None:
        self._capacity_mah = capacity_mah
        self._hover_current_a = hover_current_a
        self._hover_cmd_sq = hover_cmd * hover_cmd
        self.reset()

    def reset(self) -> None:
        self._consumed_mah = 0.0
        self._current_a = 0.0

    def update(self, rotor_cmd: tuple[float, float, float, float], armed: bool, dt_s: float) -> None:
        if armed:
            mean_sq = sum(u * u for u in rotor_cmd) / len(rotor_cmd)
            self._current_a = _IDLE_CURRENT_A + self._hover_current_a * mean_sq / self._hover_cmd_sq
        else:
            self._current_a = _IDLE_CURRENT_A
        self._consumed_mah = min(self._capacity_mah, self._consumed_mah + self._current_a * dt_s / 3.6)

    @property
    def state(self) -> BatteryState:
        remaining = 1.0 - self._consumed_mah / self._capacity_mah
        cell_v = _CELL_EMPTY_V + (_CELL_FULL_V - _CELL_EMPTY_V) * remaining
        return BatteryState(_CELLS * cell_v, self._current_a, self._consumed_mah, remaining)
