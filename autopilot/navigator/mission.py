"""MissionExecutive: flies the stored mission as a continuous position/velocity/acceleration reference.

It is the navigator's AUTO.MISSION source. The reference point moves along the legs between
waypoints at the speeds the items carry, on the navigator's one PathReference, and flies through
waypoints; it comes to rest at a hold, a loiter, a delay, before a land and at the last
waypoint.

Reached items are reported in order (`pop_reached`): a flown-through waypoint when the vehicle
comes within its acceptance radius or passes it, a stop once the vehicle is inside the radius
and any hold time is over, a takeoff at its altitude, a land on touchdown (the land detector's
decision). When the mission ends on a land the vehicle lands and stays in AUTO.MISSION (the
commander disarms it); a NAV_RETURN_TO_LAUNCH item sets `wants_rtl`, which the navigator's
mission mode returns to the commander as a request for AUTO.RTL; otherwise it holds at the last
waypoint.

The navigator calls `setpoint` every control tick while in AUTO.MISSION. A gap of more than
RESUME_GAP_US between calls is a pause (another mode flew meanwhile): the executive picks up
the current item again from where the vehicle is. A new mission, or a new current item set by
a GCS, takes effect at once in the same way.
"""

import enum
import math
from dataclasses import dataclass

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.mission.geometry import MissionFrames
from autopilot.mission.plan import Kind, PlanSettings, Step, compile_plan
from autopilot.mission.store import MissionStore
from autopilot.types import ParamReader, Vec3
from sim import vec3
from sim.frames import quat_yaw
from sim.mavlink import MissionState
from sim.quadrotor import QuadState

from .land import land_descent
from .path_reference import Following, PathReference, unit_to
from .takeoff import climb_reached, takeoff_climb

NAN = math.nan
RESUME_GAP_US = 100_000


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
        self._path = PathReference(params)
        self._hold_ned_m: Vec3 = (0.0, 0.0, 0.0)
        self._yaw_rad = NAN
        self._wait_until_us = 0
        self._passed: list[_Passed] = []
        self._reached: list[int] = []
        self.started = False
        self.complete = False
        self.wants_rtl = False

    # -- SetpointSource -----------------------------------------------------------------------

    def engage_refusal(self, now_us: int) -> str | None:
        return "no mission uploaded" if self._store.count == 0 else None

    def setpoint(self, state: QuadState, now_us: int, landed: bool) -> TrajectorySetpoint | None:
        if self._store.count == 0:
            return None
        if self._store.revision != self._revision:
            self._load(state, now_us)
        elif self._last_us is None or now_us - self._last_us > RESUME_GAP_US:
            self._resume(state, now_us)
        dt_s = 0.0 if self._last_us is None else max(now_us - self._last_us, 0) * 1e-6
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
            return self._path.setpoint(dt_s, self._yaw_rad)
        self._path.clear()
        if self._phase is Phase.DESCEND:
            return self._descend(landed)
        return TrajectorySetpoint.hold(self._hold_ned_m, self._yaw_rad)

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
        self._yaw_rad = quat_yaw(state.q_wxyz)
        self._passed.clear()
        self._path.clear()
        if self.complete:
            self._phase = Phase.DONE
            return
        self._begin(self._store.current_seq, now_us)
        if self._path.leg is not None:  # keep the speed the vehicle already has along the new leg
            self._path.keep_speed(state.vel_ned_mps)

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
            self._leg_to(step, speed_mps)
            self._phase = Phase.FLY

    def _leg_to(self, step: Step, speed_mps: float) -> None:
        here = self._hold_ned_m
        target = vec3.as_vec3(here[i] if math.isnan(step.pos_ned_m[i]) else step.pos_ned_m[i] for i in range(3))
        if step.kind is Kind.TAKEOFF:
            self._path.clear()
            self._path.start_leg(*takeoff_climb(here, target[2], self._params))
            return
        self._path.start_leg(here, target, step.speed_mps, step.pass_mps, speed_mps, step.next_ned_m,
                             step.curvature_ned_per_m, self._following(step))

    def _following(self, step: Step) -> Following | None:
        """The leg after a flown-through waypoint, when it is flown too (its nominal acceleration joins this one's)."""
        following = next((s for s in self._steps[self._idx + 1:] if s.kind is not Kind.SPEED), None)
        if step.next_ned_m is None or following is None or following.kind not in (Kind.WAYPOINT, Kind.LOITER):
            return None
        return Following(following.pos_ned_m, following.speed_mps, following.pass_mps)

    # -- flying -------------------------------------------------------------------------------

    def _advance(self, state: QuadState, now_us: int, dt_s: float) -> None:
        """Move the reference on, through as many leg ends as dt_s covers."""
        time_left_s = self._path.lag_time_s(state.pos_ned_m, dt_s)
        while self._phase is Phase.FLY:
            leg = self._path.current
            time_left_s = leg.advance(time_left_s)
            if not leg.done or not self._arrive(state, now_us) or time_left_s <= 0.0:
                return

    def _arrive(self, state: QuadState, now_us: int) -> bool:
        """The reference is at the end of its leg: move on if the item allows it now; False to wait."""
        step, leg = self._steps[self._idx], self._path.current
        self._hold_ned_m = leg.end_ned_m
        if not step.stop:
            after = step.next_ned_m if step.next_ned_m is not None else leg.end_ned_m
            self._passed.append(_Passed(step, unit_to(leg.end_ned_m, after, leg.dir_ned)))
            self._begin(self._idx + 1, now_us, leg.speed_mps)
            return True
        if not self._vehicle_at(step, leg.end_ned_m, state):
            return False
        self._flush_passed()
        if step.kind is Kind.LAND:
            self._phase = Phase.DESCEND
        elif step.hold_s > 0.0:
            self._phase, self._wait_until_us = Phase.WAIT, now_us + int(step.hold_s * 1e6)
        else:
            self._mark_reached(self._idx)
            self._begin(self._idx + 1, now_us)
        return True

    def _vehicle_at(self, step: Step, target: Vec3, state: QuadState) -> bool:
        if step.kind is Kind.TAKEOFF:
            return climb_reached(state, target[2], self._params)
        return math.dist(state.pos_ned_m, target) <= step.radius_m

    def _report_passed(self, state: QuadState) -> None:
        while self._passed:
            passed = self._passed[0]
            if passed.dir_out is None:
                self._mark_reached(self._passed.pop(0).step.seq)
                continue
            offset = [p - w for p, w in zip(state.pos_ned_m, passed.step.pos_ned_m, strict=True)]
            beyond = sum(o * d for o, d in zip(offset, passed.dir_out, strict=True)) >= 0.0
            if not beyond and math.sqrt(sum(o * o for o in offset)) > passed.step.radius_m:
                return
            self._mark_reached(self._passed.pop(0).step.seq)

    def _flush_passed(self) -> None:
        for passed in self._passed:
            self._mark_reached(passed.step.seq)
        self._passed.clear()

    def _descend(self, landed: bool) -> TrajectorySetpoint:
        """The land descent over the land point; the item is reached on touchdown (the land detector's)."""
        if landed and not self.complete:
            self._mark_reached(self._idx)
            self.complete = True
        n, e, _ = self._hold_ned_m
        return land_descent((n, e), self._yaw_rad, self._params)

    def _mark_reached(self, seq: int) -> None:
        self._reached.append(seq)
        self.started = True

