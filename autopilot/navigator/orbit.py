"""PX4's Orbit mode (NAVIGATION_STATE_ORBIT, flown by FlightTaskOrbit): onto a circle, then round it.

MAV_CMD_DO_ORBIT enters it, and sent again while orbiting changes the running orbit; a NaN field
keeps what the orbit has (on entry: the vehicle's own position, 1 m, 1 m/s, facing the centre, as
PX4). The geometry is `autopilot.orbit_reference.OrbitReference`; this class is the mode around it.
"""

import math
from dataclasses import dataclass

from autopilot.control.setpoint import NAN, NAN3, TrajectorySetpoint
from autopilot.orbit_reference import OrbitLimits, OrbitReference
from autopilot.types import Event, OrbitStatus, ParamReader, Vec3
from sim.quadrotor import QuadState

from .mode import FollowUp, yaw_of


@dataclass(frozen=True, slots=True)
class OrbitRequest:
    """MAV_CMD_DO_ORBIT's parameters with the centre in local NED metres: radius (signed: positive is
    clockwise seen from above), tangential speed, ORBIT_YAW_BEHAVIOUR; NaN keeps the orbit's value."""

    radius_m: float = NAN
    velocity_mps: float = NAN
    yaw_behaviour: float = NAN
    centre_ned_m: Vec3 = NAN3


def orbit_limits(params: ParamReader) -> OrbitLimits:
    """FlightTaskOrbit's limits from the parameters it reads."""
    return OrbitLimits(radius_max_m=params.get("MC_ORBIT_RAD_MAX"), on_altitude_m=params.get("NAV_MC_ALT_RAD"),
                       approach_speed_mps=params.get("MPC_XY_CRUISE"), approach_acc_mps2=params.get("MPC_ACC_HOR"),
                       yawrate_max_radps=math.radians(params.get("MPC_YAWRAUTO_MAX")))


class Orbit:
    def __init__(self, params: ParamReader, request: OrbitRequest) -> None:
        self._params = params
        self._request = request
        self._reference: OrbitReference | None = None

    def activate(self, state: QuadState, now_us: int) -> Event | None:
        self._reference = OrbitReference(orbit_limits(self._params), state.pos_ned_m, yaw_of(state))
        self.command(self._request)
        return None

    def command(self, request: OrbitRequest) -> None:
        """A DO_ORBIT while orbiting: the new values, NaN keeping the old."""
        n, e, d = request.centre_ned_m
        self._active().command(radius_m=request.radius_m, velocity_mps=request.velocity_mps,
                               yaw_behaviour=request.yaw_behaviour, centre_ne_m=(n, e), centre_down_m=d)

    @property
    def status(self) -> OrbitStatus:
        reference = self._active()
        return OrbitStatus(reference.signed_radius_m, reference.centre_ned_m)

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint:
        return self._active().setpoint(state.pos_ned_m, state.vel_ned_mps, now_us)

    @property
    def finished(self) -> FollowUp | None:
        """Never: it orbits until another mode is chosen."""
        return None

    def _active(self) -> OrbitReference:
        if self._reference is None:
            raise RuntimeError("activate() first")
        return self._reference
