"""Failures at a simulated time, from the command line: `--fail UNIT:TYPE[:INSTANCE]@SECONDS` (pure).

    specs = [parse_failure("gps:off@30"), parse_failure("motor:off:1@12.5"), parse_failure("gps:ok@60")]
    schedule = FailureSchedule(specs)
    for spec in schedule.due(now_us): failures.inject(spec.unit, spec.kind, spec.instance)

Units: gyro, accel, baro, gps, motor, battery, mavlink (the MAVLink signal); types: ok, off,
stuck, wrong, as PX4's `failure` console command names them; the instance is 1-based as PX4's
(0, the default, all). Each becomes the MAV_CMD_INJECT_FAILURE the vehicle would have received
at that simulated time (SYS_FAILURE_EN is not needed: the command line is the operator). A
combination the vehicle does not simulate is refused here, so a script fails at the start
rather than at second 30.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.failure.injection import Failures, unit_name
from sim.errors import UserError
from sim.mavlink import FailureType, FailureUnit

UNITS = {
    "gyro": FailureUnit.SENSOR_GYRO, "accel": FailureUnit.SENSOR_ACCEL, "baro": FailureUnit.SENSOR_BARO,
    "gps": FailureUnit.SENSOR_GPS, "motor": FailureUnit.SYSTEM_MOTOR, "battery": FailureUnit.SYSTEM_BATTERY,
    "mavlink": FailureUnit.SYSTEM_MAVLINK_SIGNAL,
}
TYPES = {"ok": FailureType.OK, "off": FailureType.OFF, "stuck": FailureType.STUCK, "wrong": FailureType.WRONG}
FAIL_SYNTAX = "UNIT:TYPE[:INSTANCE]@SECONDS, e.g. gps:off@30 or motor:off:1@12"


@dataclass(frozen=True, slots=True)
class FailureSpec:
    unit: FailureUnit
    kind: FailureType
    instance: int
    at_us: int

    def describe(self) -> str:
        which = f" {self.instance}" if self.instance else ""
        return f"{unit_name(self.unit)}{which} {self.kind.name.lower()} at {self.at_us / 1e6:g} s"


def parse_failure(text: str) -> FailureSpec:
    """One --fail value; UserError (one line) for bad syntax or a failure the vehicle does not simulate."""
    what, at, seconds = text.partition("@")
    fields = what.split(":")
    if not at or len(fields) not in (2, 3):
        raise UserError(f"--fail {text!r}: expected {FAIL_SYNTAX}")
    unit, kind = UNITS.get(fields[0].strip().lower()), TYPES.get(fields[1].strip().lower())
    if unit is None:
        raise UserError(f"--fail {text!r}: unknown unit {fields[0]!r} (use {', '.join(UNITS)})")
    if kind is None:
        raise UserError(f"--fail {text!r}: unknown type {fields[1]!r} (use {', '.join(TYPES)})")
    instance = fields[2].strip() if len(fields) == 3 else "0"
    if not instance.isdigit():
        raise UserError(f"--fail {text!r}: instance {instance!r} must be a whole number (1 the first, 0 all)")
    try:
        at_s = float(seconds)
    except ValueError:
        at_s = math.nan
    if not (math.isfinite(at_s) and at_s >= 0.0):
        raise UserError(f"--fail {text!r}: the time {seconds!r} must be simulated seconds >= 0")
    refusal = Failures().inject(unit, kind, int(instance)).reason
    if refusal is not None:
        raise UserError(f"--fail {text!r}: {refusal}")
    return FailureSpec(unit, kind, int(instance), round(at_s * 1e6))


class FailureSchedule:
    def __init__(self, specs: list[FailureSpec] | tuple[FailureSpec, ...] = ()) -> None:
        self._pending = sorted(specs, key=lambda s: s.at_us)

    @property
    def pending(self) -> tuple[FailureSpec, ...]:
        return tuple(self._pending)

    def due(self, now_us: int) -> list[FailureSpec]:
        """The failures whose time has come, in time order (each once)."""
        count = next((i for i, s in enumerate(self._pending) if s.at_us > now_us), len(self._pending))
        due, self._pending = self._pending[:count], self._pending[count:]
        return due
