"""Descend: PX4's NAVIGATION_STATE_DESCEND, the landing a vehicle without a horizontal position makes.

No horizontal position to hold, so it holds the horizontal velocity at zero as well as the estimate
still knows it (dead reckoning) and sinks at MPC_LAND_SPEED until the land detector says landed.
PX4 reports it as AUTO.LAND, and so does the commander.
"""

from autopilot.control.setpoint import NAN, TrajectorySetpoint
from autopilot.types import Event, ParamReader
from sim.quadrotor import QuadState

from .mode import FollowUp, yaw_of


class Descend:
    def __init__(self, params: ParamReader) -> None:
        self._params = params
        self._yaw_rad = NAN

    def activate(self, state: QuadState, now_us: int) -> Event | None:
        self._yaw_rad = yaw_of(state)
        return None

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint | None:
        if landed:
            return None
        sink_mps = self._params.get("MPC_LAND_SPEED")
        return TrajectorySetpoint((NAN, NAN, NAN), (0.0, 0.0, sink_mps), yaw_rad=self._yaw_rad)

    @property
    def finished(self) -> FollowUp | None:
        return None
