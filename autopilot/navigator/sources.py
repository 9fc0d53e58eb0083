"""AUTO.MISSION and OFFBOARD: the navigator modes that fly what a setpoint source gives."""

from typing import Protocol

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import Event
from sim.mavlink import FlightMode
from sim.quadrotor import QuadState

from .mode import FollowUp


class SetpointSource(Protocol):
    def engage_refusal(self, now_us: int) -> str | None:
        """None when the mode may engage now; otherwise the reason, for the ACK's STATUSTEXT."""


class OffboardSource(SetpointSource, Protocol):
    def setpoint(self, state: QuadState, now_us: int) -> TrajectorySetpoint | None:
        """The newest offboard setpoint; None once the stream is lost."""


class MissionSource(SetpointSource, Protocol):
    def setpoint(self, state: QuadState, now_us: int, landed: bool) -> TrajectorySetpoint | None:
        """The mission's reference now; None without a mission."""

    def take_rtl_request(self) -> bool:
        """True once when the mission reached NAV_RETURN_TO_LAUNCH."""


class Offboard:
    def __init__(self, source: OffboardSource) -> None:
        self._source = source

    def activate(self, state: QuadState, now_us: int) -> Event | None:
        return None

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint | None:
        return self._source.setpoint(state, now_us)

    @property
    def finished(self) -> FollowUp | None:
        return None


class Mission:
    """The mission executive as a navigator mode; a NAV_RETURN_TO_LAUNCH item finishes it with RTL."""

    def __init__(self, source: MissionSource) -> None:
        self._source = source
        self._finished: FollowUp | None = None

    def activate(self, state: QuadState, now_us: int) -> Event | None:
        return None

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint | None:
        setpoint = self._source.setpoint(state, now_us, landed)
        if self._source.take_rtl_request():
            self._finished = FollowUp(FlightMode.RTL)
        return setpoint

    @property
    def finished(self) -> FollowUp | None:
        return self._finished
