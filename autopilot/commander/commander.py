"""The commander: arming, the PX4 mode state machine and every failsafe decision (pure).

Like PX4's Commander it decides whether a request (arm, a mode, take-off, land, return,
reposition) is allowed and which mode runs; the navigator flies the mode and returns, with each
setpoint, what the mode asks for next (a follow-up mode, or that its setpoint source is lost).
Failsafes: a lost MISSION source holds (LOITER); a crash disarms; data-link loss, offboard loss,
the battery, position loss, an attitude failure and the geofence go through the failsafe arbiter
(failsafe_causes.py says what each asks for, failsafe_arbiter.py which one is flown). Arming also
runs the health checks of prearm_checks.py. It takes time (`now_us`, simulated microseconds), vehicle
state and HealthInputs as inputs and touches no I/O; its events become STATUSTEXT messages and Rerun
text logs in the vehicle.
"""

import math
from collections.abc import Callable

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.health_inputs import HEALTHY, HealthInputs
from autopilot.navigator.geofence import Geofence
from autopilot.navigator.navigator import Navigator, NavigatorOutput
from autopilot.navigator.orbit import OrbitRequest
from autopilot.types import ACCEPT, Decision, Event, Home, ParamReader, Vec3
from sim.mavlink import FlightMode, MavResult, MavSeverity
from sim.quadrotor import CrashEvent, QuadState

from .arming import Arming
from .failsafe import DataLinkMonitor
from .failsafe_arbiter import Action, FailsafeArbiter
from .failsafe_causes import FailsafeCauses, FailsafeInputs
from .prearm_checks import PreflightChecks

_MANUAL_INPUT_MODES = (FlightMode.MANUAL, FlightMode.ALTCTL, FlightMode.ACRO, FlightMode.STABILIZED,
                       FlightMode.READY)
_SOURCE_MODES = (FlightMode.MISSION, FlightMode.OFFBOARD)
_RETURNING_MODES = (FlightMode.TAKEOFF, FlightMode.LAND, FlightMode.RTL, FlightMode.ORBIT)
"""Modes that end with a disarm: the next arming starts in AUTO.LOITER."""


class Commander:
    """Boots disarmed in AUTO.LOITER; `mode` is the PX4 mode the vehicle is in."""

    def __init__(self, params: ParamReader, home: Home, navigator: Navigator, boot_us: int = 0,
                 geofence: Geofence | None = None) -> None:
        """`navigator` flies the modes this commander chooses; `geofence` (None: none) is enforced in flight."""
        self._params = params
        self._home = home
        self.mode = FlightMode.LOITER
        self._arming = Arming(params, boot_us)
        self._link = DataLinkMonitor(params)
        self._navigator = navigator
        self._events: list[Event] = []
        self._geofence = geofence
        self.preflight = PreflightChecks(params, geofence)
        self._causes = FailsafeCauses(params)
        self._failsafe = FailsafeArbiter()
        self._flown_action = Action.NONE
        self._offboard_lost = False
        self.link_lost = False
        """The GCS link was lost at the last check (while armed)."""
        self._user_mode = self.mode
        """The mode in force when no failsafe flew (COM_DLL_EXCEPT reads it)."""
        self._health = HEALTHY
        self.mission_takes_off: Callable[[], bool] = lambda: True
        """Whether the mission flies its own take-off (wired to the mission component); else MISSION
        from the ground takes off to MIS_TAKEOFF_ALT first, as PX4."""
        self._mission_after_takeoff = False
        self._state: QuadState | None = None
        """The state the last update had (the pre-arm position check, a take-off begun by arming)."""

    @property
    def home(self) -> Home:
        return self._home

    def set_home(self, home: Home) -> None:
        """DO_SET_HOME: where returns go and take-off heights count from."""
        self._home = home

    @property
    def armed(self) -> bool:
        return self._arming.armed

    @property
    def failsafe(self) -> bool:
        """A failsafe action (above a warning) is being flown: HEARTBEAT's and SYS_STATUS's failsafe flag."""
        return self._flown_action > Action.WARN

    # ----- requests (one Decision each) -------------------------------------------------------

    def prearm_failure(self, landed: bool, now_us: int, health: HealthInputs | None = None) -> str | None:
        """Why arming would be refused now, or None (also drives SYS_STATUS's PREARM_CHECK bit). `health`
        None: the one the last update had; the position checked is the last update's too."""
        mode_refusal = self._navigator.engage_refusal(self.mode, now_us, without_source="no setpoint source")
        refusal = self._arming.prearm_failure(landed, self.mode, mode_refusal)
        if refusal is not None:
            return refusal
        return self.preflight.failure(self._health if health is None else health,
                                      None if self._state is None else self._state.pos_ned_m,
                                      self._link.connected(now_us))

    def arm(self, landed: bool, now_us: int, force: bool = False, health: HealthInputs | None = None) -> Decision:
        if self.armed:
            return ACCEPT
        decision = self._arming.arm(None if force else self.prearm_failure(landed, now_us, health), landed, now_us)
        if decision.accepted:
            self._navigator.clear_trail()
            self._causes.armed(self._health if health is None else health, now_us)
            if self.mode is FlightMode.MISSION and self._state is not None and not self.mission_takes_off():
                self._take_off_for_mission(self._state, now_us)
            self._event(now_us, MavSeverity.INFO, "Armed" + (" (forced)" if force else ""))
        return self._announced(decision, now_us)

    def disarm(self, landed: bool, now_us: int, force: bool = False, why: str = "by command") -> Decision:
        if not self.armed:
            return ACCEPT
        decision = self._arming.disarm(landed, force)
        if decision.accepted:
            self._navigator.stop()
            self._failsafe.reset()
            self._flown_action = Action.NONE
            if self.mode in _RETURNING_MODES:
                self.mode = FlightMode.LOITER
            self._event(now_us, MavSeverity.INFO, f"Disarmed {why}")
        return self._announced(decision, now_us)

    def set_mode(self, mode: FlightMode, state: QuadState, landed: bool, now_us: int) -> Decision:
        """DO_SET_MODE / SET_MODE: the checks PX4 makes, then the mode's entry."""
        if mode is self.mode:
            return ACCEPT
        if mode in _MANUAL_INPUT_MODES:
            return self._refuse(f"{mode.name} needs manual control input, which treehop has none of", now_us)
        if mode in _SOURCE_MODES:
            why = self._navigator.engage_refusal(mode, now_us, without_source="not available in this autopilot yet")
            if why is None and mode is FlightMode.MISSION:
                why = self.preflight.mission_problem()
            if why is not None:
                return self._refuse(f"{mode.name} denied: {why}", now_us)
        refusal = self._failsafe_refusal(now_us)
        if refusal is not None:
            return refusal
        if mode is FlightMode.TAKEOFF:
            return self.takeoff(None, state, landed, now_us)
        if mode is FlightMode.RTL:
            return self.return_home(state, landed, now_us)
        if mode is FlightMode.ORBIT:
            return self.orbit(OrbitRequest(), state, landed, now_us)
        if mode is FlightMode.MISSION and self.armed and landed and not self.mission_takes_off():
            return self._take_off_for_mission(state, now_us)
        self._enter(mode, state, now_us)
        return ACCEPT

    def takeoff(self, height_m: float | None, state: QuadState, landed: bool, now_us: int) -> Decision:
        """Climb vertically to `height_m` above home (MIS_TAKEOFF_ALT when None), then LOITER."""
        if not self.armed:
            return self._refuse("Takeoff denied: arm first", now_us)
        refusal = self._failsafe_refusal(now_us)
        if refusal is not None:
            return refusal
        height = self._params.get("MIS_TAKEOFF_ALT") if height_m is None else height_m
        if not math.isfinite(height) or height <= 0.0:
            return self._refuse(f"Takeoff denied: height {height} m must be positive", now_us, MavResult.DENIED)
        self._navigator.takeoff(self._home.pos_ned_m[2] - height, state, now_us)
        self.mode = FlightMode.TAKEOFF
        self._event(now_us, MavSeverity.INFO, f"Takeoff to {height:.2f} m above home")
        return ACCEPT

    def land(self, state: QuadState, now_us: int) -> Decision:
        """AUTO.LAND is always allowed, as in PX4 (but a descend without position goes on)."""
        refusal = self._failsafe_refusal(now_us)
        if refusal is not None:
            return refusal
        self._enter(FlightMode.LAND, state, now_us)
        return ACCEPT

    def return_home(self, state: QuadState, landed: bool, now_us: int) -> Decision:
        """AUTO.RTL: back along the breadcrumb trail, or climb-and-return without one, then land."""
        refusal = self._failsafe_refusal(now_us)
        if refusal is not None:
            return refusal
        self._return(state, landed, now_us)
        return ACCEPT

    def _return(self, state: QuadState, landed: bool, now_us: int) -> None:
        if self.armed and not landed:
            self._add(self._navigator.start(FlightMode.RTL, state, now_us, self._home))
        if self.mode is not FlightMode.RTL:
            self._event(now_us, MavSeverity.INFO, f"Mode {FlightMode.RTL.name}")
        self.mode = FlightMode.RTL

    def reposition(self, target_ned_m: Vec3, yaw_rad: float, state: QuadState, landed: bool, now_us: int) -> Decision:
        """DO_REPOSITION: fly straight to the target and hold there (in LOITER, as PX4)."""
        if not self.armed or landed:
            return self._refuse("Reposition denied: take off first", now_us)
        refusal = self._failsafe_refusal(now_us)
        if refusal is not None:
            return refusal
        self._navigator.reposition(target_ned_m, yaw_rad, state, now_us)
        self.mode = FlightMode.LOITER
        return ACCEPT

    def orbit(self, request: OrbitRequest, state: QuadState, landed: bool, now_us: int) -> Decision:
        """MAV_CMD_DO_ORBIT (or selecting ORBIT): PX4's commander switches to NAVIGATION_STATE_ORBIT, which
        needs the vehicle in the air; refused, it is TEMPORARILY_REJECTED with "Orbit command rejected"."""
        if not self.armed or landed:
            return self._refuse("Orbit command rejected: take off first", now_us)
        refusal = self._failsafe_refusal(now_us)
        if refusal is not None:
            return refusal
        self._navigator.orbit(request, state, now_us)
        if self.mode is not FlightMode.ORBIT:
            self._event(now_us, MavSeverity.INFO, f"Mode {FlightMode.ORBIT.name}")
        self.mode = FlightMode.ORBIT
        return ACCEPT

    def deny(self, reason: str, now_us: int) -> Decision:
        """A request refused before it reached a decision here (a target outside the world): DENIED, and said."""
        return self._refuse(reason, now_us, MavResult.DENIED)

    def on_gcs_heartbeat(self, sysid: int, now_us: int) -> None:
        self._link.on_heartbeat(sysid, now_us)

    # ----- the control tick -------------------------------------------------------------------

    def update(self, state: QuadState, landed: bool, crash: CrashEvent | None,
               now_us: int, health: HealthInputs = HEALTHY) -> TrajectorySetpoint | None:
        """The setpoint to fly now, or None for motors idle (disarmed, or armed on the ground)."""
        self._health, self._state = health, state
        if crash is not None and not self._arming.crashed:
            self._arming.crashed = True
            self._event(now_us, MavSeverity.CRITICAL, f"Crash: the vehicle hit {crash.what}")
            self.disarm(landed, now_us, force=True, why="after a crash")
        if self.armed:
            self._run_failsafes(state, landed, now_us, health)
        why = self._arming.auto_disarm_due(landed, self.mode, now_us)
        if why is not None:
            self.disarm(True, now_us, why=why)
        if not self.armed:
            return None
        output = self._navigator.update(state, landed, now_us)
        if output.source_lost or output.follow_up is not None:
            output = self._react(output, state, landed, now_us)
        return output.setpoint

    def drain_events(self) -> list[Event]:
        events, self._events = self._events, []
        return events

    # ----- helpers ----------------------------------------------------------------------------

    def _react(self, output: NavigatorOutput, state: QuadState, landed: bool, now_us: int) -> NavigatorOutput:
        """The navigator's request: the failsafe for a lost source, or the finished mode's follow-up."""
        follow_up = output.follow_up
        if output.source_lost and self.mode is FlightMode.OFFBOARD:
            self._offboard_lost = True  # COM_OBL_RC_ACT, at once
            self._run_failsafes(state, landed, now_us, self._health)
            if self.armed and self.mode is FlightMode.OFFBOARD:  # a stronger failsafe already flown: hold
                self._enter(FlightMode.LOITER, state, now_us)
        elif output.source_lost or follow_up is None:
            self._event(now_us, MavSeverity.CRITICAL, f"Failsafe: {self.mode.name} setpoints lost, holding position")
            self._enter(FlightMode.LOITER, state, now_us)
        elif follow_up.mode is FlightMode.RTL:
            self._return(state, landed, now_us)
        else:
            if self._mission_after_takeoff:
                self._mission_after_takeoff = False
                self._enter(FlightMode.MISSION, state, now_us)
                return self._navigator.update(state, landed, now_us)
            if self.mode is FlightMode.TAKEOFF:
                self._event(now_us, MavSeverity.INFO, "Takeoff complete, holding")
            if not (self.mode is FlightMode.RTL and follow_up.mode is FlightMode.LAND):
                self.mode = follow_up.mode  # PX4's RTL lands as part of RTL: the mode stays RTL
            self._navigator.continue_with(follow_up, state, now_us)
        return self._navigator.update(state, landed, now_us)

    def _run_failsafes(self, state: QuadState, landed: bool, now_us: int, health: HealthInputs) -> None:
        """The causes that hold now, the arbiter's choice, and the switch to it when it changes."""
        breach = self._geofence.breach(state) if self._geofence is not None and not landed else None
        user_landing = self.mode is FlightMode.LAND and not self.failsafe
        if not self.failsafe:
            self._user_mode = self.mode
        self.link_lost = self._link.lost(now_us)
        inputs = FailsafeInputs(health, user_landing, self.link_lost, self._offboard_lost, breach, self._user_mode)
        action = self._failsafe.update(self._causes.now(inputs, now_us), now_us, self._params.get("COM_FAIL_ACT_T"))
        self._events.extend(self._failsafe.drain_events())
        previous, self._flown_action = self._flown_action, action
        if action is previous:
            return
        if action <= Action.WARN:
            if previous > Action.WARN and not landed:  # ended with its condition: hold where it is
                self._enter(FlightMode.LOITER, state, now_us)
        elif action is Action.HOLD:
            self._enter(FlightMode.LOITER, state, now_us)
        elif action is Action.RTL:
            self._return(state, landed, now_us)
        elif action is Action.LAND:
            self._enter(FlightMode.LAND, state, now_us)
        elif action is Action.DESCEND:
            self._navigator.descend(state, now_us)
            self._enter_reported(FlightMode.LAND, now_us)
        elif action >= Action.DISARM:
            if action is Action.TERMINATE:
                self._arming.terminated = True
            self.disarm(landed, now_us, force=True,
                        why="by flight termination" if action is Action.TERMINATE else "by failsafe")

    def _take_off_for_mission(self, state: QuadState, now_us: int) -> Decision:
        """A mission without a take-off item, started on the ground: climb to MIS_TAKEOFF_ALT, then fly it.
        PX4's mission flies that climb itself, so the mode reported is MISSION throughout."""
        height = self._params.get("MIS_TAKEOFF_ALT")
        self._navigator.takeoff(self._home.pos_ned_m[2] - height, state, now_us)
        self._enter_reported(FlightMode.MISSION, now_us)
        self._mission_after_takeoff = True
        self._event(now_us, MavSeverity.INFO, f"Mission has no takeoff item: taking off to {height:.2f} m first")
        return ACCEPT

    def _failsafe_refusal(self, now_us: int) -> Decision | None:
        """A user's mode request: refused while a failsafe that a mode change cannot end is flown, else it
        ends the failsafes that a mode change ends (PX4's user takeover)."""
        blocking = self._failsafe.blocking()
        if blocking is not None:
            return self._refuse(f"Mode change denied: failsafe {blocking.action.label} ({blocking.text})", now_us)
        self._failsafe.took_over()
        self._flown_action = self._failsafe.selected
        self._offboard_lost = self._mission_after_takeoff = False
        return None

    def _enter_reported(self, mode: FlightMode, now_us: int) -> None:
        if mode is not self.mode:
            self._event(now_us, MavSeverity.INFO, f"Mode {mode.name}")
        self.mode = mode

    def _enter(self, mode: FlightMode, state: QuadState, now_us: int) -> None:
        self._add(self._navigator.start(mode, state, now_us, self._home))
        self._enter_reported(mode, now_us)

    def _refuse(self, reason: str, now_us: int, result: MavResult = MavResult.TEMPORARILY_REJECTED) -> Decision:
        return self._announced(Decision(result, reason), now_us)

    def _announced(self, decision: Decision, now_us: int) -> Decision:
        """A refusal is also an event (its STATUSTEXT), as PX4 explains a refused command."""
        if not decision.accepted:
            self._event(now_us, MavSeverity.CRITICAL, decision.reason or "refused")
        return decision

    def _event(self, now_us: int, severity: MavSeverity, text: str) -> None:
        self._events.append(Event(now_us, severity, text))

    def _add(self, event: Event | None) -> None:
        if event is not None:
            self._events.append(event)
