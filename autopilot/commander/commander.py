"""The commander: arming, the PX4 mode state machine and every failsafe decision (pure).

Like PX4's Commander it decides whether a request (arm, a mode, take-off, land, return,
reposition) is allowed and which mode runs; the navigator flies the mode and returns, with each
setpoint, what the mode asks for next (a follow-up mode, or that its setpoint source is lost).
Failsafes: a lost MISSION or OFFBOARD source holds (LOITER); data-link loss runs NAV_DLL_ACT; a
crash disarms. It takes time (`now_us`, simulated microseconds) and vehicle state as inputs and
touches no I/O; its events become STATUSTEXT messages and Rerun text logs in the vehicle.
"""

import math

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.navigator.navigator import Navigator, NavigatorOutput
from autopilot.navigator.orbit import OrbitRequest
from autopilot.types import ACCEPT, Decision, Event, Home, ParamReader, Vec3
from sim.mavlink import FlightMode, MavResult, MavSeverity
from sim.quadrotor import CrashEvent, QuadState

from .arming import Arming
from .failsafe import DataLinkMonitor

_MANUAL_INPUT_MODES = (FlightMode.MANUAL, FlightMode.ALTCTL, FlightMode.ACRO, FlightMode.STABILIZED,
                       FlightMode.READY)
_SOURCE_MODES = (FlightMode.MISSION, FlightMode.OFFBOARD)
_RETURNING_MODES = (FlightMode.TAKEOFF, FlightMode.LAND, FlightMode.RTL, FlightMode.ORBIT)
"""Modes that end with a disarm: the next arming starts in AUTO.LOITER."""


class Commander:
    """Boots disarmed in AUTO.LOITER; `mode` is the PX4 mode the vehicle is in."""

    def __init__(self, params: ParamReader, home: Home, navigator: Navigator, boot_us: int = 0) -> None:
        """`navigator` flies the modes this commander chooses."""
        self._params = params
        self._home = home
        self.mode = FlightMode.LOITER
        self._arming = Arming(params, boot_us)
        self._link = DataLinkMonitor(params)
        self._navigator = navigator
        self._events: list[Event] = []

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
    def link_lost(self) -> bool:
        return self._link.lost

    # ----- requests (one Decision each) -------------------------------------------------------

    def prearm_failure(self, landed: bool, now_us: int) -> str | None:
        """Why arming would be refused now, or None (also drives SYS_STATUS's PREARM_CHECK bit)."""
        mode_refusal = self._navigator.engage_refusal(self.mode, now_us, without_source="no setpoint source")
        return self._arming.prearm_failure(landed, self.mode, mode_refusal)

    def arm(self, landed: bool, now_us: int, force: bool = False) -> Decision:
        if self.armed:
            return ACCEPT
        decision = self._arming.arm(None if force else self.prearm_failure(landed, now_us), landed, now_us)
        if decision.accepted:
            self._navigator.clear_trail()
            self._event(now_us, MavSeverity.INFO, "Armed" + (" (forced)" if force else ""))
        return self._announced(decision, now_us)

    def disarm(self, landed: bool, now_us: int, force: bool = False, why: str = "by command") -> Decision:
        if not self.armed:
            return ACCEPT
        decision = self._arming.disarm(landed, force)
        if decision.accepted:
            self._navigator.stop()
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
            refusal = self._navigator.engage_refusal(mode, now_us, without_source="not available in this autopilot yet")
            if refusal is not None:
                return self._refuse(f"{mode.name} denied: {refusal}", now_us)
        if mode is FlightMode.TAKEOFF:
            return self.takeoff(None, state, landed, now_us)
        if mode is FlightMode.RTL:
            return self.return_home(state, landed, now_us)
        if mode is FlightMode.ORBIT:
            return self.orbit(OrbitRequest(), state, landed, now_us)
        self._enter(mode, state, now_us)
        return ACCEPT

    def takeoff(self, height_m: float | None, state: QuadState, landed: bool, now_us: int) -> Decision:
        """Climb vertically to `height_m` above home (MIS_TAKEOFF_ALT when None), then LOITER."""
        if not self.armed:
            return self._refuse("Takeoff denied: arm first", now_us)
        height = self._params.get("MIS_TAKEOFF_ALT") if height_m is None else height_m
        if not math.isfinite(height) or height <= 0.0:
            return self._refuse(f"Takeoff denied: height {height} m must be positive", now_us, MavResult.DENIED)
        self._navigator.takeoff(self._home.pos_ned_m[2] - height, state, now_us)
        self.mode = FlightMode.TAKEOFF
        self._event(now_us, MavSeverity.INFO, f"Takeoff to {height:.2f} m above home")
        return ACCEPT

    def land(self, state: QuadState, now_us: int) -> Decision:
        """AUTO.LAND is always allowed, as in PX4."""
        self._enter(FlightMode.LAND, state, now_us)
        return ACCEPT

    def return_home(self, state: QuadState, landed: bool, now_us: int) -> Decision:
        """AUTO.RTL: back along the breadcrumb trail, or climb-and-return without one, then land."""
        if self.armed and not landed:
            self._add(self._navigator.start(FlightMode.RTL, state, now_us, self._home))
        self.mode = FlightMode.RTL
        return ACCEPT

    def reposition(self, target_ned_m: Vec3, yaw_rad: float, state: QuadState, landed: bool, now_us: int) -> Decision:
        """DO_REPOSITION: fly straight to the target and hold there (in LOITER, as PX4)."""
        if not self.armed or landed:
            return self._refuse("Reposition denied: take off first", now_us)
        self._navigator.reposition(target_ned_m, yaw_rad, state, now_us)
        self.mode = FlightMode.LOITER
        return ACCEPT

    def orbit(self, request: OrbitRequest, state: QuadState, landed: bool, now_us: int) -> Decision:
        """MAV_CMD_DO_ORBIT (or selecting ORBIT): PX4's commander switches to NAVIGATION_STATE_ORBIT, which
        needs the vehicle in the air; refused, it is TEMPORARILY_REJECTED with "Orbit command rejected"."""
        if not self.armed or landed:
            return self._refuse("Orbit command rejected: take off first", now_us)
        self._navigator.orbit(request, state, now_us)
        if self.mode is not FlightMode.ORBIT:
            self._event(now_us, MavSeverity.INFO, f"Mode {FlightMode.ORBIT.name}")
        self.mode = FlightMode.ORBIT
        return ACCEPT

    def deny(self, reason: str, now_us: int) -> Decision:
        """A request refused before it reached a decision here (a target outside the world): DENIED, and said."""
        return self._refuse(reason, now_us, MavResult.DENIED)

    def on_gcs_heartbeat(self, now_us: int) -> None:
        if self._link.on_heartbeat(now_us):
            self._event(now_us, MavSeverity.NOTICE, "Data link regained")

    # ----- the control tick -------------------------------------------------------------------

    def update(self, state: QuadState, landed: bool, crash: CrashEvent | None,
               now_us: int) -> TrajectorySetpoint | None:
        """The setpoint to fly now, or None for motors idle (disarmed, or armed on the ground)."""
        if crash is not None and not self._arming.crashed:
            self._arming.crashed = True
            self._event(now_us, MavSeverity.CRITICAL, f"Crash: the vehicle hit {crash.what}")
            self.disarm(landed, now_us, force=True, why="after a crash")
        self._check_link(state, landed, now_us)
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
        if output.source_lost or follow_up is None:
            self._event(now_us, MavSeverity.CRITICAL, f"Failsafe: {self.mode.name} setpoints lost, holding position")
            self._enter(FlightMode.LOITER, state, now_us)
        elif follow_up.mode is FlightMode.RTL:
            self.return_home(state, landed, now_us)
        else:
            if self.mode is FlightMode.TAKEOFF:
                self._event(now_us, MavSeverity.INFO, "Takeoff complete, holding")
            self.mode = follow_up.mode
            self._navigator.continue_with(follow_up, state, now_us)
        return self._navigator.update(state, landed, now_us)

    def _check_link(self, state: QuadState, landed: bool, now_us: int) -> None:
        failsafe_mode = self._link.check(self.armed, landed, now_us)
        if failsafe_mode is None:
            return
        self._event(now_us, MavSeverity.CRITICAL, "Failsafe: data link lost")
        if failsafe_mode is FlightMode.LAND:
            self.land(state, now_us)
        else:
            self.set_mode(failsafe_mode, state, False, now_us)

    def _enter(self, mode: FlightMode, state: QuadState, now_us: int) -> None:
        self._add(self._navigator.start(mode, state, now_us, self._home))
        if mode is not self.mode:
            self._event(now_us, MavSeverity.INFO, f"Mode {mode.name}")
        self.mode = mode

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
