"""AUTO.LOITER (and POSCTL without sticks): brake to the stopping point, then hold there."""

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import Event, ParamReader, Vec3
from sim.quadrotor import QuadState

from .mode import FollowUp, Stop, yaw_of


class Loiter:
    """`at`: hold there at once (the top of a take-off); None: brake from the present motion, unless
    `brake` is False (the hold at boot or after disarming: where the vehicle is when it arms)."""

    def __init__(self, params: ParamReader, at: tuple[Vec3, float] | None = None, brake: bool = True) -> None:
        self._params = params
        self._at = at
        self._brake = brake
        self._stop: Stop | None = None

    def activate(self, state: QuadState, now_us: int) -> Event | None:
        if self._at is not None:
            return None
        if self._brake:
            self._stop = Stop(state, self._params, now_us)
            self._at = (self._stop.stop_ned_m, yaw_of(state))
        else:
            self._at = (state.pos_ned_m, yaw_of(state))
        return None

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint | None:
        if self._at is None:
            raise RuntimeError("activate() first")
        pos, yaw = self._at
        braking = self._stop.setpoint(yaw, now_us) if self._stop else None
        if braking is not None:
            return braking
        return None if landed else TrajectorySetpoint.hold(pos, yaw)

    @property
    def finished(self) -> FollowUp | None:
        return None
