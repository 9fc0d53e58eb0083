"""The injected failures: what MAV_CMD_INJECT_FAILURE and `--fail` have broken, as PX4 SITL serves them (pure).

    failures = Failures()
    decision = failures.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, instance=0)   # ACCEPTED, or why not
    failures.sensor_fault("gps") ; failures.motors_off ; failures.battery ; failures.link_silenced
    failures.failed_sensors        # ("GPS",): the names a pre-arm refusal gives
    failures.version               # counts accepted changes (the wiring applies them when it moves)

What each failure does (PX4's simulator and failure detector): the GPS OFF publishes nothing,
STUCK repeats its last sample, WRONG reports a position one degree of latitude and longitude
away; the barometer, accelerometer and gyro OFF or STUCK; a motor OFF (param3 the motor, 1-4,
0 all) gives no thrust; the battery OFF reads empty (PX4's "battery empty") and WRONG reads just
below BAT_CRIT_THR (PX4's SYS_FAIL_BAT_LVL default); the MAVLink signal OFF: the vehicle hears
nothing but the command that restores it. FAILURE_TYPE_OK restores the unit. Instances are
1-based as PX4's (0 = all); the vehicle has one of each sensor and one battery. Any other unit,
type or instance is refused as PX4 refuses it: UNSUPPORTED with the reason.
"""

from __future__ import annotations

from autopilot.types import ACCEPT, Decision
from sim.mavlink import FailureType, FailureUnit, MavResult
from sim.sensors import Fault

MOTOR_COUNT = 4
SENSOR_UNITS = {
    FailureUnit.SENSOR_GYRO: ("gyro", "gyro"),
    FailureUnit.SENSOR_ACCEL: ("accel", "accelerometer"),
    FailureUnit.SENSOR_BARO: ("baro", "barometer"),
    FailureUnit.SENSOR_GPS: ("gps", "GPS"),
}
"""Each injectable sensor: its name in sim.sensors and the name messages and pre-arm refusals give."""
SUPPORTED: dict[FailureUnit, tuple[FailureType, ...]] = {
    FailureUnit.SENSOR_GYRO: (FailureType.OFF, FailureType.STUCK),
    FailureUnit.SENSOR_ACCEL: (FailureType.OFF, FailureType.STUCK),
    FailureUnit.SENSOR_BARO: (FailureType.OFF, FailureType.STUCK),
    FailureUnit.SENSOR_GPS: (FailureType.OFF, FailureType.STUCK, FailureType.WRONG),
    FailureUnit.SYSTEM_MOTOR: (FailureType.OFF,),
    FailureUnit.SYSTEM_BATTERY: (FailureType.OFF, FailureType.WRONG),
    FailureUnit.SYSTEM_MAVLINK_SIGNAL: (FailureType.OFF,),
}
_FAULTS = {FailureType.OK: Fault.OK, FailureType.OFF: Fault.OFF, FailureType.STUCK: Fault.STUCK,
           FailureType.WRONG: Fault.WRONG}


def unit_name(unit: FailureUnit) -> str:
    if unit in SENSOR_UNITS:
        return SENSOR_UNITS[unit][1]
    return {FailureUnit.SYSTEM_MOTOR: "motor", FailureUnit.SYSTEM_BATTERY: "battery",
            FailureUnit.SYSTEM_MAVLINK_SIGNAL: "MAVLink signal"}.get(unit, unit.name.lower().split("_", 1)[1])


class Failures:
    def __init__(self) -> None:
        self._types: dict[FailureUnit, FailureType] = {}
        self._motors_off: frozenset[int] = frozenset()
        self.version = 0

    def inject(self, unit_value: int, type_value: int, instance: int) -> Decision:
        """One injection (MAV_CMD_INJECT_FAILURE's param1-3); ACCEPTED, or UNSUPPORTED with the reason."""
        try:
            unit, kind = FailureUnit(unit_value), FailureType(type_value)
        except ValueError:
            return Decision(MavResult.UNSUPPORTED, f"Failure injection: unit {unit_value}, type {type_value} unknown")
        what = f"{unit_name(unit)} {kind.name.lower()}"
        if unit not in SUPPORTED or (kind is not FailureType.OK and kind not in SUPPORTED[unit]):
            return Decision(MavResult.UNSUPPORTED, f"Failure injection: {what} is not simulated")
        if unit is FailureUnit.SYSTEM_MOTOR:
            if not 0 <= instance <= MOTOR_COUNT:
                return Decision(MavResult.UNSUPPORTED,
                                f"Failure injection: no motor {instance} (1-{MOTOR_COUNT}, 0 all)")
            chosen = frozenset(range(MOTOR_COUNT)) if instance == 0 else frozenset((instance - 1,))
            self._motors_off = self._motors_off | chosen if kind is FailureType.OFF else self._motors_off - chosen
        elif instance not in (0, 1):
            return Decision(MavResult.UNSUPPORTED, f"Failure injection: no {unit_name(unit)} {instance} (the vehicle "
                                                   "has one: instance 1, or 0 for all)")
        elif kind is FailureType.OK:
            self._types.pop(unit, None)
        else:
            self._types[unit] = kind
        self.version += 1
        return ACCEPT

    def type_of(self, unit: FailureUnit) -> FailureType:
        return self._types.get(unit, FailureType.OK)

    def sensor_fault(self, sensor: str) -> Fault:
        """The fault of one sim.sensors sensor ("gyro", "accel", "baro", "gps")."""
        unit = next(u for u, (name, _) in SENSOR_UNITS.items() if name == sensor)
        return _FAULTS[self.type_of(unit)]

    @property
    def motors_off(self) -> frozenset[int]:
        """The motors (0-3) without power."""
        return self._motors_off

    @property
    def battery(self) -> FailureType:
        return self.type_of(FailureUnit.SYSTEM_BATTERY)

    @property
    def link_silenced(self) -> bool:
        return self.type_of(FailureUnit.SYSTEM_MAVLINK_SIGNAL) is FailureType.OFF

    @property
    def failed_sensors(self) -> tuple[str, ...]:
        return tuple(label for unit, (_, label) in SENSOR_UNITS.items() if unit in self._types)
