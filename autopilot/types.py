"""Types the autopilot's parts exchange: a request's Decision, an operator Event, the Home position, and
what an orbit reports."""

from dataclasses import dataclass
from typing import Protocol

from sim.mavlink import MavResult, MavSeverity
from sim.vec3 import Vec3


class ParamReader(Protocol):
    def get(self, name: str) -> float: ...


@dataclass(frozen=True, slots=True)
class Decision:
    """The outcome of a request: a MAV_RESULT and, when refused, the reason."""

    result: MavResult
    reason: str | None = None

    @property
    def accepted(self) -> bool:
        return self.result == MavResult.ACCEPTED


ACCEPT = Decision(MavResult.ACCEPTED)


@dataclass(frozen=True, slots=True)
class Event:
    """Something the operator should read: becomes a STATUSTEXT and a Rerun TextLog."""

    time_us: int
    severity: MavSeverity
    text: str


@dataclass(frozen=True, slots=True)
class Home:
    """The home position: NED metres relative to the map origin, and the heading at spawn."""

    pos_ned_m: Vec3
    yaw_rad: float


@dataclass(frozen=True, slots=True)
class OrbitStatus:
    """The orbit being flown, as ORBIT_EXECUTION_STATUS reports it: the signed radius (positive clockwise
    seen from above) and the centre in NED metres from the map origin."""

    radius_m: float
    centre_ned_m: Vec3
