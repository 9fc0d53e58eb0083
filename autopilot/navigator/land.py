"""AUTO.LAND: brake to a stop, then the one land descent; touchdown is the land detector's to decide."""

from autopilot.control.setpoint import NAN, TrajectorySetpoint
from autopilot.types import Event, ParamReader, Vec3
from sim.quadrotor import QuadState

from .mode import FollowUp, Stop, yaw_of


def land_descent(at_ne_m: tuple[float, float], yaw_rad: float, params: ParamReader) -> TrajectorySetpoint:
    """Hold north and east, sink at MPC_LAND_SPEED (the descent every landing flies)."""
    n, e = at_ne_m
    return TrajectorySetpoint((n, e, NAN), (NAN, NAN, params.get("MPC_LAND_SPEED")), yaw_rad=yaw_rad)


class Land:
    """`at`: land there at once (the end of a return); None: brake from the present motion first."""

    def __init__(self, params: ParamReader, at: tuple[Vec3, float] | None = None) -> None:
        self._params = params
        self._at = at
        self._stop: Stop | None = None

    def activate(self, state: QuadState, now_us: int) -> Event | None:
        if self._at is None:
            self._stop = Stop(state, self._params, now_us)
            self._at = (self._stop.stop_ned_m, yaw_of(state))
        return None

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint | None:
        if self._at is None:
            raise RuntimeError("activate() first")
        (n, e, _), yaw = self._at
        braking = self._stop.setpoint(yaw, now_us) if self._stop else None
        if braking is not None:
            return braking
        return None if landed else land_descent((n, e), yaw, self._params)

    @property
    def finished(self) -> FollowUp | None:
        return None
