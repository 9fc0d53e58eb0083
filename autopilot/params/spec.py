"""ParamSpec: one parameter's name, type, default, range, unit and one-line description.

Names follow PX4 where PX4 has the same quantity and carry the `TH_` prefix otherwise; a
name is at most 16 characters because MAVLink's param_id is char[16].
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from enum import IntEnum

from sim.mavlink import MavParamType

MAX_NAME_LENGTH = 16
_NAME_PATTERN = re.compile(r"^[A-Z][A-Z0-9_]*$")


class ParamType(IntEnum):
    """The value type, numbered as MAVLink's MAV_PARAM_TYPE."""

    INT32 = MavParamType.INT32
    FLOAT = MavParamType.REAL32


class ParamError(ValueError):
    """A parameter value or name was refused; str() is the reason. Nothing was changed."""


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """One parameter. min_value / max_value bound the value inclusively; unit is "" when unitless."""

    name: str
    type: ParamType
    default: float
    min_value: float
    max_value: float
    unit: str
    description: str

    def __post_init__(self) -> None:
        if len(self.name) > MAX_NAME_LENGTH or not _NAME_PATTERN.match(self.name):
            raise ValueError(f"parameter name {self.name!r}: upper snake case, at most {MAX_NAME_LENGTH} characters")
        if not self.min_value <= self.default <= self.max_value:
            raise ValueError(f"{self.name}: default {self.default} outside [{self.min_value}, {self.max_value}]")

    def checked(self, value: object) -> float | int:
        """value as this parameter stores it (int for INT32, float for FLOAT), or ParamError with the reason."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(f"{self.name}: {value!r} is not a number")
        if not math.isfinite(value):
            raise ParamError(f"{self.name}: {value} is not a finite number")
        if self.type is ParamType.INT32:
            if value != int(value):
                raise ParamError(f"{self.name}: {value} is not an integer (the parameter is INT32)")
            value = int(value)
        else:
            value = float(value)
        if not self.min_value <= value <= self.max_value:
            unit = f" {self.unit}" if self.unit else ""
            raise ParamError(f"{self.name}: {value:g}{unit} is outside [{self.min_value:g}, {self.max_value:g}]{unit}")
        return value


def float_param(
    name: str, default: float, min_value: float, max_value: float, unit: str, description: str
) -> ParamSpec:
    return ParamSpec(name, ParamType.FLOAT, float(default), float(min_value), float(max_value), unit, description)


def int_param(name: str, default: int, min_value: int, max_value: int, unit: str, description: str) -> ParamSpec:
    return ParamSpec(name, ParamType.INT32, default, min_value, max_value, unit, description)
