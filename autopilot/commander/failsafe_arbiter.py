"""The failsafe arbiter: from the causes that hold now to the one action the vehicle takes (pure).

As PX4's failsafe framework (commander/failsafe/framework.cpp): a cause triggers its action once,
on the tick its condition starts (or worsens, as a battery going from low to critical); the most
severe of the triggered actions is the one flown, so a weaker one never replaces a stronger one (a
link-loss return does not cancel a battery emergency land). An action ends as its clear condition
says: when its condition ends (a warning, a descend without position), on the user's mode change or
disarm (hold, return, land), or never (termination). A return or land that takes over from
flight without a failsafe first holds for COM_FAIL_ACT_T, PX4's hold delay. Each start and each end
of a cause is one Event (a STATUSTEXT).
"""

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum, IntEnum

from autopilot.types import Event
from sim.mavlink import MavSeverity


class Action(IntEnum):
    """PX4's failsafe actions, least severe first (the subset a multicopter without manual control has)."""

    NONE = 0
    WARN = 1
    HOLD = 2
    RTL = 3
    LAND = 4
    DESCEND = 5
    DISARM = 6
    TERMINATE = 7

    @property
    def label(self) -> str:
        return _LABELS[self]


_LABELS = {Action.NONE: "no action", Action.WARN: "warning", Action.HOLD: "Hold", Action.RTL: "Return",
           Action.LAND: "Land", Action.DESCEND: "Descend", Action.DISARM: "Disarm", Action.TERMINATE: "Terminate"}
_DELAYED = (Action.RTL, Action.LAND)
"""What PX4's hold delay applies to: a warning, hold, disarm or termination acts at once, and so does a
descend (there is no position to hold)."""
_MIN_HOLD_DELAY_S = 0.1


class Clear(Enum):
    WHEN_CONDITION_CLEARS = "when its condition ends"
    ON_MODE_CHANGE_OR_DISARM = "on a mode change or disarm"
    NEVER = "never"


class Cause(Enum):
    """What went wrong: (what the trigger says, what the end says)."""

    DATA_LINK = ("data link lost", "Data link regained")
    OFFBOARD = ("offboard setpoints lost", "Offboard control regained")
    BATTERY = ("battery", "Battery failsafe cleared")
    POSITION = ("position estimate lost", "Position estimate regained")
    ATTITUDE = ("attitude failure", "Attitude failure cleared")
    GEOFENCE = ("geofence breached", "Geofence: back inside")


@dataclass(frozen=True, slots=True)
class Request:
    """What one cause asks for now; `text` names the condition (a change of text is a new trigger)."""

    action: Action
    text: str
    clear: Clear = Clear.ON_MODE_CHANGE_OR_DISARM


class FailsafeArbiter:
    """`update` each tick while armed: the action to fly; `took_over` on a user's mode change; `reset` on disarm."""

    def __init__(self) -> None:
        self._conditions: dict[Cause, Request] = {}
        self._triggered: dict[Cause, Request] = {}
        self._delayed: Action | None = None
        self._delay_end_us = 0
        self._events: list[Event] = []

    @property
    def selected(self) -> Action:
        """The most severe triggered action (before the hold delay)."""
        return max((request.action for request in self._triggered.values()), default=Action.NONE)

    def blocking(self) -> Request | None:
        """A triggered action the user may not leave by a mode change (a descend without position, a termination)."""
        held = [r for r in self._triggered.values()
                if r.action > Action.WARN and r.clear is not Clear.ON_MODE_CHANGE_OR_DISARM]
        return max(held, key=lambda r: r.action, default=None)

    def update(self, conditions: Mapping[Cause, Request], now_us: int, hold_delay_s: float) -> Action:
        """`conditions`: every cause whose condition holds now, with what its parameter asks for."""
        before = self.selected
        for cause, request in conditions.items():
            previous = self._conditions.get(cause)
            if previous is None or (previous.text != request.text and request.action >= previous.action):
                self._trigger(cause, request, before, now_us, hold_delay_s)
        for cause in self._conditions.keys() - conditions.keys():
            if self._conditions[cause].action is not Action.NONE:
                self._event(now_us, MavSeverity.NOTICE, cause.value[1])
            triggered = self._triggered.get(cause)
            if triggered is not None and triggered.clear is Clear.WHEN_CONDITION_CLEARS:
                del self._triggered[cause]
        self._conditions = dict(conditions)
        return self._after_delay(before, now_us, hold_delay_s)

    def took_over(self) -> None:
        """The user chose a mode: the actions that clear on a mode change end (their causes stay until they end)."""
        self._triggered = {c: r for c, r in self._triggered.items() if r.clear is not Clear.ON_MODE_CHANGE_OR_DISARM}
        self._delayed = None

    def reset(self) -> None:
        """Disarmed: no failsafe runs, and a cause still present triggers again after the next arming."""
        self._conditions, self._triggered, self._delayed = {}, {}, None

    def drain_events(self) -> list[Event]:
        events, self._events = self._events, []
        return events

    def _trigger(self, cause: Cause, request: Request, before: Action, now_us: int, hold_delay_s: float) -> None:
        if request.action is Action.NONE:
            return
        self._triggered[cause] = request
        if request.action is Action.WARN:
            self._event(now_us, MavSeverity.WARNING, request.text)
            return
        if request.action < before:
            outcome = f"{before.label} continues"
        elif self._delays(request.action, before, hold_delay_s):
            outcome = f"Hold, then {request.action.label} in {hold_delay_s:g} s"
        else:
            outcome = request.action.label
        self._event(now_us, MavSeverity.CRITICAL, f"Failsafe activated: {request.text} ({outcome})")

    def _delays(self, action: Action, before: Action, hold_delay_s: float) -> bool:
        return action in _DELAYED and before <= Action.HOLD and hold_delay_s > _MIN_HOLD_DELAY_S

    def _after_delay(self, before: Action, now_us: int, hold_delay_s: float) -> Action:
        selected = self.selected
        if selected > before and self._delays(selected, before, hold_delay_s) and self._delayed is None:
            self._delayed, self._delay_end_us = selected, now_us + int(hold_delay_s * 1e6)
        if self._delayed is not None:
            if selected != self._delayed or now_us >= self._delay_end_us:
                self._delayed = None
            else:
                return Action.HOLD
        return selected

    def _event(self, now_us: int, severity: MavSeverity, text: str) -> None:
        self._events.append(Event(now_us, severity, text))
