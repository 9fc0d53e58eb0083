"""MissionExecutive: flies the stored mission as a continuous position/velocity/acceleration reference.

It is the commander's setpoint source for AUTO.MISSION. The reference point moves along the
legs between waypoints at the speeds the items carry (see `leg.py`) and flies through
waypoints; it comes to rest at a hold, a loiter, a delay, before a land and at the last
waypoint. The reference slows when the vehicle falls behind by more than MPC_XY_ERR_MAX and
stops at twice that, so it never runs away from a vehicle that cannot keep up.

Reached items are reported in order (`pop_reached`): a flown-through waypoint when the vehicle
comes within its acceptance radius or passes it, a stop once the vehicle is inside the radius
and any hold time is over, a takeoff at its altitude, a land on touchdown. When the mission
ends on a land the vehicle lands and stays in AUTO.MISSION (the commander's land detector
disarms it); a NAV_RETURN_TO_LAUNCH item sets `wants_rtl` for the vehicle to switch the
commander to AUTO.RTL; otherwise it holds at the last waypoint.

The commander calls `setpoint` every control tick while in AUTO.MISSION. A gap of more than
RESUME_GAP_US between calls is a pause (another mode flew meanwhile): the executive picks up
the current item again from where the vehicle is. A new mission, or a new current item set by
a GCS, takes effect at once in the same way.
"""

import enum
import math
from dataclasses import dataclass

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import ParamReader
from sim.frames import quat_to_euler
from sim.mavlink import MissionState
from sim.quadrotor import QuadState

from .geometry import MissionFrames
from .leg import Leg, Vec3
from .plan import Kind, PlanSettings, Step, compile_plan, corner_speed_limit
from .store import MissionStore

NAN = math.nan
RESUME_GAP_US = 100_000
_LAND_STILL_MPS = 0.1
_LAND_STILL_US = 1_000_000
ACC_FF_SMOOTHING_S = 0.1
"""Time constant of the acceleration feed-forward: cruise-and-brake legs step their acceleration,
and a stepped feed-forward kicks the velocity loop's derivative term into oscillation."""


class Phase(enum.Enum):
    FLY = enum.auto()
    WAIT = enum.auto()
    DESCEND = enum.auto()
    DONE = enum.auto()


@dataclass(frozen=True, slots=True)
class _Passed:
    """An item the reference is past but the vehicle has yet to reach (dir_out None: a DO item, due next)."""

    step: Step
    dir_out: Vec3 | None


class MissionExecutive:
    """Turns the MissionStore's items into TrajectorySetpoints; times are simulated microseconds."""

    def __init__(self, store: MissionStore, frames: MissionFrames, params: ParamReader) -> None:
        self._store, self._frames, self._params = store, frames, params
        self._revision: int | None = None
        self._last_us: int | None = None
        self._steps: tuple[Step, ...] = ()
        self._idx = 0
        self._phase = Phase.DONE
        self._leg: Leg | None = None
        self._hold_ned_m: Vec3 = (0.0, 0.0, 0.0)
        self._yaw_rad = NAN
        self._wait_until_us = 0
        self._descent_started_us = 0
        self._descent_still_since_us: int | None = None
        self._scale = 1.0
        self._acc_ff: Vec3 = (0.0, 0.0, 0.0)
        self._passed: list[_Passed] = []
        self._reached: list[int] = []
        self.started = False
        self.complete = False
        self.wants_rtl = False

    # -- SetpointSource -----------------------------------------------------------------------

    def engage_refusal(self, now_us: int) -> str | None:
        return "no mission uploaded" if self._store.count == 0 else None

    def setpoint(self, state: QuadState, now_us: int) -> TrajectorySetpoint | None:
        if self._store.count == 0:
            return None
        if self._store.revision != self._revision:
            self._load(state, now_us)
        elif self._last_us is None or now_us - self._last_us > RESUME_GAP_US:
            self._resume(state, now_us)
        dt_s = max(now_us - self._last_us, 0) * 1e-6
        self._last_us = now_us
        if self._phase is Phase.FLY:
            self._advance(state, now_us, dt_s)
        if self._phase is Phase.WAIT and now_us >= self._wait_until_us:
            self._mark_reached(self._idx)
            self._begin(self._idx + 1, now_us)
            if self._phase is Phase.FLY:
                self._advance(state, now_us, 0.0)
        self._report_passed(state)
        if self._phase is Phase.FLY:
            pos, vel, acc = self._leg.sample()
            scale, blend = self._scale, min(dt_s / ACC_FF_SMOOTHING_S, 1.0)
            self._acc_ff = tuple(f + (a * scale * scale - f) * blend for f, a in zip(self._acc_ff, acc))
            return TrajectorySetpoint(pos, tuple(v * scale for v in vel), self._acc_ff, self._yaw_rad)
        self._acc_ff = (0.0, 0.0, 0.0)
        if self._phase is Phase.DESCEND:
            return self._descend(state, now_us)
        return TrajectorySetpoint(self._hold_ned_m, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), self._yaw_rad)

    def mission_state(self, in_mission_mode: bool) -> MissionState:
        """MISSION_CURRENT.mission_state as PX4 reports it."""
        if self._store.count == 0:
            return MissionState.NO_MISSION
        if self._revision != self._store.revision:
            return MissionState.ACTIVE if in_mission_mode else MissionState.NOT_STARTED
        if self.complete:
            return MissionState.COMPLETE
        if in_mission_mode:
            return MissionState.ACTIVE
        return MissionState.PAUSED if self.started else MissionState.NOT_STARTED

    def engaged(self, now_us: int) -> bool:
        """True while the commander is flying this source (it asked for a setpoint lately)."""
        return self._last_us is not None and 0 <= now_us - self._last_us <= RESUME_GAP_US

    def pop_reached(self) -> list[int]:
        """The items reached since the last call, in order (for MISSION_ITEM_REACHED)."""
        reached, self._reached = self._reached, []
        return reached

    # -- starting and resuming ----------------------------------------------------------------

    def _load(self, state: QuadState, now_us: int) -> None:
        settings = PlanSettings(self._params.get("MPC_XY_CRUISE"), self._params.get("NAV_ACC_RAD"))
        self._steps = compile_plan(self._store.mission.items, self._frames, settings)
        self._revision = self._store.revision
        self.started = self.complete = self.wants_rtl = False
        self._resume(state, now_us)

    def _resume(self, state: QuadState, now_us: int) -> None:
        self._last_us = now_us
        self._hold_ned_m = state.pos_ned_m
        self._yaw_rad = quat_to_euler(state.q_wxyz)[2]
        self._passed.clear()
        self._leg = None
        if self.complete:
            self._phase = Phase.DONE
            return
        self._begin(self._store.current_seq, now_us)
        if self._leg is not None:  # keep the speed the vehicle already has along the new leg
            along = sum(v * d for v, d in zip(state.vel_ned_mps, self._leg.dir_ned))
            self._leg.speed_mps = min(max(along, 0.0), self._leg.cruise_mps)

    def _begin(self, idx: int, now_us: int, speed_mps: float = 0.0) -> None:
        """Start item idx from the current reference point (DO items take effect and pass at once)."""
        while idx < len(self._steps) and self._steps[idx].kind is Kind.SPEED:
            if self._passed:  # reported in order, after the waypoints still to be passed
                self._passed.append(_Passed(self._steps[idx], None))
            else:
                self._mark_reached(idx)
            idx += 1
        if idx >= len(self._steps):
            self._idx = len(self._steps) - 1
            self._phase, self.complete = Phase.DONE, True
            return
        self._idx = idx
        self._store.advance(idx)
        step = self._steps[idx]
        if math.isfinite(step.yaw_rad):
            self._yaw_rad = step.yaw_rad
        if step.kind is Kind.DELAY:
            self._phase, self._wait_until_us = Phase.WAIT, now_us + int(step.hold_s * 1e6)
        elif step.kind is Kind.RTL:
            self._mark_reached(idx)
            self._phase, self.complete, self.wants_rtl = Phase.DONE, True, True
        else:
            self._leg = self._leg_to(step, speed_mps)
            self._phase = Phase.FLY

    def _leg_to(self, step: Step, speed_mps: float) -> Leg:
        here = self._hold_ned_m
        target = tuple(here[i] if math.isnan(step.pos_ned_m[i]) else step.pos_ned_m[i] for i in range(3))
        accel = self._params.get("MPC_ACC_HOR")
        if step.kind is Kind.TAKEOFF:
            return Leg(here, (here[0], here[1], target[2]), self._params.get("MPC_TKO_SPEED"), 0.0, accel)
        previous = self._leg
        flown_through = previous is not None and not previous.stop
        curvature_start = previous.curvature_end_per_m if flown_through else (0.0, 0.0, 0.0)
        pass_mps = step.pass_mps
        if step.next_ned_m is not None:
            pass_mps = min(pass_mps, corner_speed_limit(here, target, step.next_ned_m, accel))
        leg = Leg(here, target, step.speed_mps, pass_mps, accel, curvature_start, step.curvature_ned_per_m)
        leg.speed_mps = speed_mps
        own_mps2 = leg.nominal_accel_mps2()
        leg.ff_start_mps2 = previous.ff_end_mps2 if previous is not None and not previous.stop else own_mps2
        leg.ff_end_mps2 = own_mps2 if leg.stop else 0.5 * (own_mps2 + self._next_leg_accel(step, target, pass_mps, accel))
        leg.tangent_start = previous.tangent_end if previous is not None and not previous.stop else leg.dir_ned
        if not leg.stop:
            after = _unit_to(target, step.next_ned_m, leg.dir_ned)
            leg.tangent_end = _unit_to((0.0, 0.0, 0.0), tuple(a + b for a, b in zip(leg.dir_ned, after)), leg.dir_ned)
        else:
            leg.tangent_end = leg.dir_ned
        return leg

    def _next_leg_accel(self, step: Step, here: Vec3, speed_mps: float, accel_mps2: float) -> float:
        """The nominal path acceleration of the leg after a flown-through waypoint (0 if it is not flown)."""
        following = next((s for s in self._steps[self._idx + 1:] if s.kind is not Kind.SPEED), None)
        if following is None or following.kind not in (Kind.WAYPOINT, Kind.LOITER):
            return 0.0
        nominal = Leg(here, following.pos_ned_m, following.speed_mps, following.pass_mps, accel_mps2)
        nominal.speed_mps = speed_mps
        return nominal.nominal_accel_mps2()

    # -- flying -------------------------------------------------------------------------------

    def _advance(self, state: QuadState, now_us: int, dt_s: float) -> None:
        """Move the reference on, through as many leg ends as dt_s covers."""
        error_m = math.dist(self._leg.sample()[0], state.pos_ned_m)
        self._scale = min(max(2.0 - error_m / self._params.get("MPC_XY_ERR_MAX"), 0.0), 1.0)
        time_left_s = dt_s * self._scale
        while self._phase is Phase.FLY:
            time_left_s = self._leg.advance(time_left_s)
            if not self._leg.done or not self._arrive(state, now_us) or time_left_s <= 0.0:
                return

    def _arrive(self, state: QuadState, now_us: int) -> bool:
        """The reference is at the end of its leg: move on if the item allows it now; False to wait."""
        step, leg = self._steps[self._idx], self._leg
        self._hold_ned_m = leg.end_ned_m
        if not step.stop:
            self._passed.append(_Passed(step, _unit_to(leg.end_ned_m, step.next_ned_m, leg.dir_ned)))
            self._begin(self._idx + 1, now_us, leg.speed_mps)
            return True
        if not self._vehicle_at(step, leg.end_ned_m, state):
            return False
        self._flush_passed()
        if step.kind is Kind.LAND:
            self._phase, self._descent_started_us, self._descent_still_since_us = Phase.DESCEND, now_us, None
        elif step.hold_s > 0.0:
            self._phase, self._wait_until_us = Phase.WAIT, now_us + int(step.hold_s * 1e6)
        else:
            self._mark_reached(self._idx)
            self._begin(self._idx + 1, now_us)
        return True

    def _vehicle_at(self, step: Step, target: Vec3, state: QuadState) -> bool:
        if step.kind is Kind.TAKEOFF:
            return abs(state.pos_ned_m[2] - target[2]) <= self._params.get("NAV_MC_ALT_RAD")
        return math.dist(state.pos_ned_m, target) <= step.radius_m

    def _report_passed(self, state: QuadState) -> None:
        while self._passed:
            passed = self._passed[0]
            if passed.dir_out is None:
                self._mark_reached(self._passed.pop(0).step.seq)
                continue
            offset = [p - w for p, w in zip(state.pos_ned_m, passed.step.pos_ned_m)]
            beyond = sum(o * d for o, d in zip(offset, passed.dir_out)) >= 0.0
            if not beyond and math.sqrt(sum(o * o for o in offset)) > passed.step.radius_m:
                return
            self._mark_reached(self._passed.pop(0).step.seq)

    def _flush_passed(self) -> None:
        for passed in self._passed:
            self._mark_reached(passed.step.seq)
        self._passed.clear()

    def _descend(self, state: QuadState, now_us: int) -> TrajectorySetpoint:
        """Descend at MPC_LAND_SPEED over the land point; touchdown is the vehicle staying still."""
        n, e, _ = self._hold_ned_m
        still = abs(state.vel_ned_mps[2]) < _LAND_STILL_MPS and now_us - self._descent_started_us > _LAND_STILL_US
        if not still:
            self._descent_still_since_us = None
        elif self._descent_still_since_us is None:
            self._descent_still_since_us = now_us
        elif now_us - self._descent_still_since_us >= _LAND_STILL_US and not self.complete:
            self._mark_reached(self._idx)
            self.complete = True
        vz = self._params.get("MPC_LAND_SPEED")
        return TrajectorySetpoint((n, e, NAN), (NAN, NAN, vz), (NAN, NAN, NAN), self._yaw_rad)

    def _mark_reached(self, seq: int) -> None:
        self._reached.append(seq)
        self.started = True


def _unit_to(start: Vec3, end: Vec3, fallback: Vec3) -> Vec3:
    """The unit vector from start towards end (fallback when they coincide)."""
    delta = [b - a for a, b in zip(start, end)]
    norm = math.sqrt(sum(d * d for d in delta))
    return tuple(d / norm for d in delta) if norm > 1e-9 else fallback
