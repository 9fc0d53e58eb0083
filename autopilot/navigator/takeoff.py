"""AUTO.TAKEOFF: the one take-off climb (also the mission's takeoff item), then LOITER at the top."""

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import Event, ParamReader, Vec3
from sim.mavlink import FlightMode
from sim.quadrotor import QuadState

from .mode import FollowUp, yaw_of
from .path_reference import PathReference


def takeoff_climb(here_ned_m: Vec3, target_down_m: float, params: ParamReader) -> tuple[Vec3, Vec3, float, float]:
    """The climb leg (start, end, cruise, end speed): straight up from where the vehicle is, at MPC_TKO_SPEED."""
    n, e, d = here_ned_m
    return (n, e, d), (n, e, target_down_m), params.get("MPC_TKO_SPEED"), 0.0


def climb_reached(state: QuadState, target_down_m: float, params: ParamReader) -> bool:
    """Within NAV_MC_ALT_RAD of the take-off altitude."""
    return abs(state.pos_ned_m[2] - target_down_m) <= params.get("NAV_MC_ALT_RAD")


class Takeoff:
    def __init__(self, params: ParamReader, target_down_m: float) -> None:
        self._params = params
        self._target_down_m = target_down_m
        self._path = PathReference(params)
        self._yaw_rad = 0.0
        self._last_us = 0
        self._finished: FollowUp | None = None

    def activate(self, state: QuadState, now_us: int) -> Event | None:
        self._yaw_rad = yaw_of(state)
        self._last_us = now_us
        n, e, d = state.pos_ned_m
        self._path.start_leg(*takeoff_climb((n, e, d), min(d, self._target_down_m), self._params))
        return None

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint:
        dt_s = max(now_us - self._last_us, 0) * 1e-6
        self._last_us = now_us
        leg = self._path.current
        leg.advance(self._path.lag_time_s(state.pos_ned_m, dt_s))
        if leg.done and climb_reached(state, leg.end_ned_m[2], self._params):
            self._finished = FollowUp(FlightMode.LOITER, leg.end_ned_m, self._yaw_rad)
        return self._path.setpoint(dt_s, self._yaw_rad)

    @property
    def finished(self) -> FollowUp | None:
        return self._finished
