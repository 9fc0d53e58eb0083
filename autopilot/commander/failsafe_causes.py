"""Which failsafe causes hold now and what their parameters ask for (pure), as PX4's Failsafe::checkStateAndMode.

- data link: lost after COM_DL_LOSS_T without the GCS's heartbeat, NAV_DLL_ACT (ignored in a user's LAND, and
  in the user's MISSION, LOITER (PX4's Hold) or OFFBOARD when COM_DLL_EXCEPT has that mode's bit, PX4's
  isFailsafeIgnored on the user-intended mode: a failsafe flown meanwhile does not change which mode that is);
- offboard: the stream stopped for COM_OF_LOSS_T in OFFBOARD, COM_OBL_RC_ACT (position, altitude and
  stabilized fall back to hold: treehop has no sticks to fly them with);
- battery: HealthInputs.battery_warning with COM_LOW_BAT_ACT; only a level worse than at arming acts;
- position: no horizontal estimate: descend while the height is known (COM_POS_FS_ACT 0), else terminate;
- attitude (the failure detector, FD_FAIL_R / FD_FAIL_P): within COM_SPOOLUP_TIME + 3 s of arming
  disarm; later terminate, unless CBRK_FLIGHTTERM is 121212 (PX4's default), which makes it a warning;
- geofence: a breach (or a predicted one) with GF_ACTION.
"""

from dataclasses import dataclass

from autopilot.health_inputs import HealthInputs
from autopilot.params.tables.failsafe import CBRK_FLIGHTTERM_KEY
from autopilot.types import ParamReader
from sim.mavlink import FlightMode, MavBatteryChargeState

from .failsafe_arbiter import Action, Cause, Clear, Request

_NEVER = Clear.NEVER
_NAV_DLL_ACT = {1: Action.HOLD, 2: Action.RTL, 3: Action.LAND, 5: Action.TERMINATE, 6: Action.DISARM}
_COM_OBL_RC_ACT = {0: Action.HOLD, 1: Action.HOLD, 2: Action.HOLD, 3: Action.RTL, 4: Action.LAND, 5: Action.HOLD,
                   6: Action.TERMINATE, 7: Action.DISARM}
_COM_DLL_EXCEPT_BITS = {FlightMode.MISSION: 1, FlightMode.LOITER: 2, FlightMode.OFFBOARD: 4}
_GF_ACTION = {0: Action.NONE, 1: Action.WARN, 2: Action.HOLD, 3: Action.RTL, 4: Action.TERMINATE, 5: Action.LAND}
_LOW_BAT_RETURN, _LOW_BAT_LAND, _LOW_BAT_RETURN_OR_LAND = 1, 2, 3
_BATTERY_TEXT = {
    MavBatteryChargeState.LOW: "Low battery level! Return advised",
    MavBatteryChargeState.CRITICAL: "Critical battery level! Return now",
    MavBatteryChargeState.EMERGENCY: "Emergency battery level! Land now",
}
_EARLY_FAILURE_S = 3.0
"""PX4 disarms instead of terminating for a failure this long after the spool-up (still on the ground)."""


@dataclass(frozen=True, slots=True)
class FailsafeInputs:
    health: HealthInputs
    user_landing: bool
    """The user chose LAND (PX4 ignores the data link then)."""
    link_lost: bool
    offboard_lost: bool
    fence_breach: str | None
    """Why the vehicle is, or is about to be, outside its geofence; None inside."""
    user_mode: FlightMode | None = None
    """The mode the user chose last (PX4's user-intended mode; it stays while a failsafe flies another)."""


class FailsafeCauses:
    """`armed(...)` at each arming; `now(...)` each tick: the causes that hold and what each asks for."""

    def __init__(self, params: ParamReader) -> None:
        self._params = params
        self._armed_us = 0
        self._battery_at_arming = MavBatteryChargeState.OK

    def armed(self, health: HealthInputs, now_us: int) -> None:
        self._armed_us = now_us
        self._battery_at_arming = health.battery_warning

    def now(self, inputs: FailsafeInputs, now_us: int) -> dict[Cause, Request]:
        get = self._params.get
        causes: dict[Cause, Request] = {}
        if inputs.link_lost and not inputs.user_landing and not self._link_loss_excepted(inputs.user_mode):
            action = int(get("NAV_DLL_ACT"))
            if action in _NAV_DLL_ACT:
                causes[Cause.DATA_LINK] = _request(_NAV_DLL_ACT[action], Cause.DATA_LINK.value[0])
        if inputs.offboard_lost:
            causes[Cause.OFFBOARD] = _request(_COM_OBL_RC_ACT[int(get("COM_OBL_RC_ACT"))], Cause.OFFBOARD.value[0])
        battery = self._battery(inputs.health.battery_warning)
        if battery is not None:
            causes[Cause.BATTERY] = battery
        position = self._position(inputs.health)
        if position is not None:
            causes[Cause.POSITION] = position
        if inputs.health.attitude_failure:
            causes[Cause.ATTITUDE] = self._attitude(now_us)
        if inputs.fence_breach is not None:
            causes[Cause.GEOFENCE] = _request(_GF_ACTION[int(get("GF_ACTION"))], inputs.fence_breach)
        return causes

    def _link_loss_excepted(self, user_mode: FlightMode | None) -> bool:
        bit = _COM_DLL_EXCEPT_BITS.get(user_mode) if user_mode is not None else None
        return bit is not None and bool(int(self._params.get("COM_DLL_EXCEPT")) & bit)

    def _battery(self, warning: MavBatteryChargeState) -> Request | None:
        text = _BATTERY_TEXT.get(warning)
        if text is None:
            return None
        setting = int(self._params.get("COM_LOW_BAT_ACT")) if warning > self._battery_at_arming else 0
        action = Action.WARN
        if warning is MavBatteryChargeState.CRITICAL and setting in (_LOW_BAT_RETURN, _LOW_BAT_RETURN_OR_LAND):
            action = Action.RTL
        elif warning is MavBatteryChargeState.EMERGENCY and setting == _LOW_BAT_RETURN:
            action = Action.RTL
        elif warning >= MavBatteryChargeState.CRITICAL and setting in (_LOW_BAT_LAND, _LOW_BAT_RETURN_OR_LAND):
            action = Action.LAND
        return _request(action, text)

    def _position(self, health: HealthInputs) -> Request | None:
        if health.horizontal_position_valid:
            return None
        if health.vertical_position_valid and int(self._params.get("COM_POS_FS_ACT")) == 0:
            return Request(Action.DESCEND, Cause.POSITION.value[0], Clear.WHEN_CONDITION_CLEARS)
        return Request(Action.TERMINATE, Cause.POSITION.value[0], _NEVER)

    def _attitude(self, now_us: int) -> Request:
        early_s = self._params.get("COM_SPOOLUP_TIME") + _EARLY_FAILURE_S
        text = "Attitude failure (FD_FAIL_R / FD_FAIL_P exceeded)"
        if now_us < self._armed_us + early_s * 1e6:
            return Request(Action.DISARM, text, _NEVER)
        if int(self._params.get("CBRK_FLIGHTTERM")) != CBRK_FLIGHTTERM_KEY:
            return Request(Action.TERMINATE, text, _NEVER)
        return Request(Action.WARN, f"{text}: termination disabled by CBRK_FLIGHTTERM",
                       Clear.WHEN_CONDITION_CLEARS)


def _request(action: Action, text: str) -> Request:
    """A warning ends with its condition; termination never; hold, return and land on a mode change or disarm."""
    if action is Action.TERMINATE:
        return Request(action, text, _NEVER)
    if action <= Action.WARN:
        return Request(action, text, Clear.WHEN_CONDITION_CLEARS)
    return Request(action, text)
