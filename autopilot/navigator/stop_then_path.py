"""The start the return and the reposition share: brake to a stop, then fly a polyline from the stopping point."""

from collections.abc import Callable

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import ParamReader, Vec3
from sim.quadrotor import QuadState

from .mode import Stop
from .path_reference import PolylinePath


class StopThenPath:
    def __init__(self, params: ParamReader, cruise_mps: float) -> None:
        self._params = params
        self._cruise_mps = cruise_mps
        self._stop: Stop | None = None
        self._path: PolylinePath | None = None
        self.arrived = False

    def begin(self, state: QuadState, path_from: Callable[[Vec3], list[Vec3]], now_us: int) -> list[Vec3]:
        """Brake now; the path is `path_from(stopping point)`, returned as flown."""
        self._stop = Stop(state, self._params, now_us)
        points = path_from(self._stop.stop_ned_m)
        self._path = PolylinePath(self._params, points, self._cruise_mps)
        return points

    @property
    def end_ned_m(self) -> Vec3:
        return self._begun()[1].end_ned_m

    def set_cruise_speed(self, cruise_mps: float) -> None:
        self._cruise_mps = cruise_mps
        if self._path is not None:
            self._path.set_cruise_speed(cruise_mps)

    def setpoint(self, state: QuadState, yaw_rad: float, now_us: int) -> TrajectorySetpoint:
        stop, path = self._begun()
        braking = stop.setpoint(yaw_rad, now_us)
        if braking is not None:
            return braking
        setpoint = path.setpoint(state.pos_ned_m, yaw_rad, now_us)
        self.arrived = self.arrived or path.finished(state.pos_ned_m)
        return setpoint

    def _begun(self) -> tuple[Stop, PolylinePath]:
        if self._stop is None or self._path is None:
            raise RuntimeError("begin() first")
        return self._stop, self._path
