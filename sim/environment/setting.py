"""The wind a run flies in, as `--wind SPEED,DIR[,TURB]` gives it (treehop-autopilot and treehop-gcs fly).

SPEED is SIM_WIND_SPD (m/s), DIR SIM_WIND_DIR (degrees clockwise from north, where the wind
comes FROM), TURB SIM_WIND_TURB (the gusts' standard deviation, m/s; default 0). A negative,
non-finite or out-of-range figure is a user's mistake (UserError, one line).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.environment.wind import TURB_MAX_MPS, WIND_MAX_MPS
from sim.errors import UserError

DIRECTION_MAX_DEG = 360.0


@dataclass(frozen=True, slots=True)
class WindSetting:
    speed_mps: float = 0.0
    from_deg: float = 180.0
    turbulence_mps: float = 0.0

    def option(self) -> str:
        """The --wind text that gives this setting (repr: the same floats come back)."""
        return f"{self.speed_mps!r},{self.from_deg!r},{self.turbulence_mps!r}"

    def as_dict(self) -> dict[str, float]:
        return {"speed_mps": self.speed_mps, "from_deg": self.from_deg, "turbulence_mps": self.turbulence_mps}


def parse_wind(text: str) -> WindSetting:
    """`SPEED,DIR[,TURB]` -> WindSetting; UserError naming --wind for anything else."""
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) not in (2, 3):
        raise UserError(f"--wind {text!r}: expected SPEED,DIR[,TURB] (m/s, degrees the wind comes from, m/s), "
                        f"e.g. --wind 3,270,0.5")
    speed, direction, turbulence = values if len(values) == 3 else (*values, 0.0)
    for name, value, high in (("speed", speed, WIND_MAX_MPS), ("direction", direction, DIRECTION_MAX_DEG),
                              ("turbulence", turbulence, TURB_MAX_MPS)):
        if not (math.isfinite(value) and 0.0 <= value <= high):
            raise UserError(f"--wind {text!r}: the {name} must be a number in [0, {high:g}], got {value:g}")
    return WindSetting(speed, direction, turbulence)
