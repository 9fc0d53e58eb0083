"""The interface every navigator mode has, and what a finished mode asks for next."""

from dataclasses import dataclass
from typing import Protocol

from autopilot.control.braking import Braking
from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import Event, ParamReader, Vec3
from sim.frames import quat_yaw
from sim.mavlink import FlightMode
from sim.quadrotor import QuadState


@dataclass(frozen=True, slots=True)
class FollowUp:
    """A finished mode's request: switch to `mode`, holding (or landing) at `hold_ned_m` when given."""

    mode: FlightMode
    hold_ned_m: Vec3 | None = None
    yaw_rad: float = 0.0


class NavigatorMode(Protocol):
    def activate(self, state: QuadState, now_us: int) -> Event | None:
        """Start from the vehicle's present state; an event for the operator, if the start has one."""

    def setpoint(self, state: QuadState, landed: bool, now_us: int) -> TrajectorySetpoint | None:
        """What to fly now; None: nothing (on the ground, motors idle; for a setpoint source: lost)."""

    @property
    def finished(self) -> FollowUp | None:
        """None while the mode runs; once done, the mode that follows it."""


def yaw_of(state: QuadState) -> float:
    return quat_yaw(state.q_wxyz)


class Stop:
    """The jerk-limited stop along the present velocity that a mode entered at speed starts with (as PX4's
    flight tasks brake): at TH_BRAKE_ACC, or MPC_ACC_HOR if larger, and MPC_JERK_AUTO."""

    def __init__(self, state: QuadState, params: ParamReader, now_us: int) -> None:
        acc = max(params.get("TH_BRAKE_ACC"), params.get("MPC_ACC_HOR"))
        self._braking: Braking | None = Braking(state.pos_ned_m, state.vel_ned_mps, state.acc_ned_mps2, acc,
                                                params.get("MPC_JERK_AUTO"), now_us)
        self.stop_ned_m: Vec3 = self._braking.stop_ned_m

    def setpoint(self, yaw_rad: float, now_us: int) -> TrajectorySetpoint | None:
        """On the way to the stopping point, turning to the heading the mode will hold; None once stopped."""
        if self._braking is None:
            return None
        if self._braking.done(now_us):
            self._braking = None
            return None
        ref = self._braking.at(now_us)
        return TrajectorySetpoint(ref.pos_ned_m, ref.vel_ned_mps, ref.acc_ned_mps2, yaw_rad=yaw_rad)
