"""HealthInputs: what the commander's failsafes and pre-arm checks read of the vehicle's health each step.

The vehicle's wiring fills it from the battery model, the estimator, the failure detector and the
injected failures; the commander only reads it (pure), so its failsafe decisions are tested with
hand-made inputs. The fields are PX4's: battery_status.warning, the estimator's position validity
(vehicle_local_position.xy_valid / v_xy_valid), failure_detector_status, and the sensors a
pre-arm check would name in "Preflight Fail: <reason>".
"""

from dataclasses import dataclass

from sim.mavlink import MavBatteryChargeState


@dataclass(frozen=True, slots=True)
class HealthInputs:
    battery_warning: MavBatteryChargeState = MavBatteryChargeState.OK
    """PX4's warning level: LOW below BAT_LOW_THR, CRITICAL below BAT_CRIT_THR, EMERGENCY below BAT_EMERGEN_THR."""
    battery_remaining_frac: float = 1.0
    horizontal_position_valid: bool = True
    """The estimate's horizontal position is usable (GPS fused recently, not dead reckoning past its limit)."""
    vertical_position_valid: bool = True
    attitude_failure: bool = False
    """The failure detector tripped: roll beyond FD_FAIL_R or pitch beyond FD_FAIL_P (PX4 terminates the flight)."""
    failed_sensors: tuple[str, ...] = ()
    """Sensors that have failed (injected or detected), by the name a pre-arm refusal gives: "GPS", "barometer"..."""


HEALTHY = HealthInputs()
