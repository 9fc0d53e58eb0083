"""DO_REPOSITION (in AUTO.LOITER, as PX4): brake, fly straight to the target, hold there."""

import math

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import Event, ParamReader, Vec3
from sim.quadrotor import QuadState

from .mode import FollowUp, yaw_of
from .stop_then_path import StopThenPath


class Reposition:
    """`yaw_rad` NaN keeps the heading the vehicle has."""

    def __init__(self, params: ParamReader, target_ned_m: Vec3, yaw_rad: float, cruise_mps: float) -> None:
        self._target_ned_m = target_ned_m
        self._yaw_rad = yaw_rad
        self._flight = StopThenPath(params, cruise_mps)

    def activate(self, state: QuadState, now_us: int) -> Event | None:
        if not math.isfinite(self._yaw_rad):
            self._yaw_rad = yaw_of(state)
        self._flight.begin(state, lambda stop_ned_m: [stop_ned_m, self._target_ned_m], now_us)
        return None

    def set_cruise_speed(self, cruise_mps: float) -> None:
        self._flight.set_cruise_speed(cruise_mps)

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint:
        if self._flight.arrived:
            return TrajectorySetpoint.hold(self._target_ned_m, self._yaw_rad)
        return self._flight.setpoint(state, self._yaw_rad, now_us)

    @property
    def finished(self) -> FollowUp | None:
        """Never: at the target it holds, in LOITER as before."""
        return None
