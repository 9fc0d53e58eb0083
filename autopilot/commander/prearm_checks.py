"""The health pre-arm checks (pure), as PX4's HealthAndArmingChecks: each failure refuses arming with a
CRITICAL "Preflight Fail: <reason>" and a TEMPORARILY_REJECTED ack.

- a failed sensor (HealthInputs.failed_sensors);
- no ground station heard within COM_DL_LOSS_T while NAV_DLL_ACT is set (PX4's rcAndDataLinkCheck:
  a link-loss failsafe needs a link);
- no horizontal position estimate (every treehop mode needs one);
- the battery: below COM_ARM_BAT_MIN when it is set (0 or more), else at a critical warning or worse
  (PX4's default COM_ARM_BAT_MIN -1 means "the critical threshold", BAT_CRIT_THR);
- the vehicle outside its geofence (the map, GF_MAX_HOR_DIST / GF_MAX_VER_DIST, the uploaded fence);
- a mission item outside the geofence (a mission that leaves the map or the fence is refused at upload already,
  but a fence uploaded after the mission, or a smaller GF_MAX_HOR_DIST, can leave it outside).
"""

import math
from collections.abc import Callable, Iterable

from autopilot.health_inputs import HealthInputs
from autopilot.navigator.geofence import Geofence
from autopilot.types import ParamReader, Vec3
from sim.mavlink import MavBatteryChargeState

PREFLIGHT_FAIL = "Preflight Fail: "

MissionPositions = Callable[[], Iterable[tuple[int, Vec3]]]
"""The stored mission's positions: (item seq, NED metres from the map origin)."""


class PreflightChecks:
    """`mission_positions` is wired once a mission component exists."""

    def __init__(self, params: ParamReader, geofence: Geofence | None = None) -> None:
        self._params = params
        self._geofence = geofence
        self.mission_positions: MissionPositions | None = None

    def failure(self, health: HealthInputs, pos_ned_m: Vec3 | None, gcs_connected: bool = True) -> str | None:
        """The first failed check as its STATUSTEXT, or None (`pos_ned_m` None: before the first estimate)."""
        reason = self._reason(health, pos_ned_m, gcs_connected)
        return None if reason is None else PREFLIGHT_FAIL + reason

    def _reason(self, health: HealthInputs, pos_ned_m: Vec3 | None, gcs_connected: bool) -> str | None:
        if health.failed_sensors:
            return f"{', '.join(health.failed_sensors)} failed"
        if not gcs_connected and int(self._params.get("NAV_DLL_ACT")) != 0:
            return "No connection to the ground control station"
        if not health.horizontal_position_valid:
            return "No valid position estimate"
        battery = self._battery(health)
        if battery is not None:
            return battery
        if self._geofence is None or pos_ned_m is None:
            return None
        outside = self._geofence.point_problem(pos_ned_m)
        if outside is not None:
            return f"Vehicle outside geofence: {outside}"
        return self.mission_problem()

    def mission_problem(self, positions: Iterable[tuple[int, Vec3]] | None = None) -> str | None:
        """The first mission item outside the geofence (PX4's mission feasibility check), or None. `positions`
        None: the stored mission's (a mission being uploaded is checked before it is stored)."""
        if positions is None and self.mission_positions is not None:
            positions = self.mission_positions()
        if self._geofence is None or positions is None:
            return None
        for seq, position in positions:
            outside = self._geofence.point_problem(position)
            if outside is not None:
                return f"Mission item {seq} outside geofence: {outside}"
        return None

    def _battery(self, health: HealthInputs) -> str | None:
        minimum = self._params.get("COM_ARM_BAT_MIN")
        if minimum >= 0.0:
            if math.isfinite(health.battery_remaining_frac) and health.battery_remaining_frac < minimum:
                return (f"Battery {health.battery_remaining_frac:.0%} is below COM_ARM_BAT_MIN "
                        f"({minimum:.0%})")
            return None
        if MavBatteryChargeState.CRITICAL <= health.battery_warning <= MavBatteryChargeState.EMERGENCY:
            return f"Battery level {health.battery_warning.name.lower()}: charge it before flight"
        return None
