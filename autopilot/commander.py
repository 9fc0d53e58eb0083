"""The commander: arming, pre-arm checks, PX4 flight modes, auto-disarm and failsafes (pure).

Like PX4's Commander plus the simple navigator modes: it decides whether a request is allowed
and, each control tick, which TrajectorySetpoint the flight controller follows. It takes time
(`now_us`, simulated microseconds) and vehicle state as inputs and touches no I/O; the events it
raises become STATUSTEXT messages and Rerun text logs in the vehicle.

AUTO.MISSION and OFFBOARD take their setpoints from a SetpointSource (the mission executive and
the offboard input). Without one, entering those modes is refused with a reason.
"""

import enum
import math
from dataclasses import dataclass
from typing import Protocol

from autopilot.control.braking import Braking
from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.rtl import BreadcrumbTrail, PathFollower, Vec3
from sim.frames import quat_to_euler
from sim.quadrotor import QuadState

NAN = math.nan
# PX4's MAV_RESULT values (pymavlink's enum names them too; kept literal so this core needs no dialect).
ACCEPTED, TEMPORARILY_REJECTED, DENIED, UNSUPPORTED, FAILED = 0, 1, 2, 3, 4

_HORIZONTAL_ACCEL_MPS2 = 2.0
_RTL_HOME_TOLERANCE_M = 2.0


class FlightMode(enum.Enum):
    """PX4 flight modes as (main mode, sub mode) of px4_custom_mode."""

    MANUAL = (1, 0)
    ALTCTL = (2, 0)
    POSCTL = (3, 0)
    READY = (4, 1)
    TAKEOFF = (4, 2)
    LOITER = (4, 3)
    MISSION = (4, 4)
    RTL = (4, 5)
    LAND = (4, 6)
    ACRO = (5, 0)
    OFFBOARD = (6, 0)
    STABILIZED = (7, 0)

    @property
    def custom_mode(self) -> int:
        """HEARTBEAT.custom_mode: main mode in bits 16-23, sub mode in bits 24-31."""
        main, sub = self.value
        return (main << 16) | (sub << 24)

    @property
    def is_auto(self) -> bool:
        return self.value[0] in (4, 6)

    @classmethod
    def from_px4(cls, main: int, sub: int) -> "FlightMode | None":
        """The mode for a DO_SET_MODE main/sub pair; POSCTL's sub modes count as POSCTL, AUTO needs a sub."""
        if main == 3:
            return cls.POSCTL
        for mode in cls:
            if mode.value == (main, sub if main == 4 else 0):
                return mode
        return None


_MANUAL_INPUT_MODES = (FlightMode.MANUAL, FlightMode.ALTCTL, FlightMode.ACRO, FlightMode.STABILIZED)
_ARMABLE_MODES = (FlightMode.LOITER, FlightMode.POSCTL, FlightMode.TAKEOFF, FlightMode.MISSION, FlightMode.OFFBOARD)


class SetpointSource(Protocol):
    """Where AUTO.MISSION and OFFBOARD get their setpoints (the mission executive, offboard input)."""

    def engage_refusal(self, now_us: int) -> str | None:
        """None when the mode may engage now; otherwise the reason, for the ACK's STATUSTEXT."""

    def setpoint(self, state: QuadState, now_us: int) -> TrajectorySetpoint | None:
        """The setpoint to follow now; None means the source is lost and the failsafe runs."""


class ParamReader(Protocol):
    def get(self, name: str) -> float: ...


class Severity(enum.IntEnum):
    """MAV_SEVERITY values used for events."""

    CRITICAL = 2
    WARNING = 4
    NOTICE = 5
    INFO = 6


@dataclass(frozen=True, slots=True)
class Event:
    """Something the operator should read: becomes a STATUSTEXT and a Rerun TextLog."""

    time_us: int
    severity: Severity
    text: str


@dataclass(frozen=True, slots=True)
class Decision:
    """The outcome of a request: a MAV_RESULT and, when refused, the reason."""

    result: int
    reason: str | None = None

    @property
    def accepted(self) -> bool:
        return self.result == ACCEPTED


ACCEPT = Decision(ACCEPTED)


@dataclass(frozen=True, slots=True)
class Home:
    """The home position: NED metres relative to the map origin, and the heading at spawn."""

    pos_ned_m: Vec3
    yaw_rad: float


def yaw_of(state: QuadState) -> float:
    return quat_to_euler(state.q_wxyz)[2]


class Commander:
    """Arming state, flight mode and the setpoint logic of the simple navigator modes."""

    def __init__(self, params: ParamReader, home: Home, ceiling_down_m: float = -math.inf, boot_us: int = 0) -> None:
        """`ceiling_down_m`: the highest point (smallest NED down, m) a climb-and-return may reach."""
        self._params = params
        self.home = home
        self._ceiling_down_m = ceiling_down_m
        self.armed = False
        self.mode = FlightMode.LOITER
        self.mission: SetpointSource | None = None
        self.offboard: SetpointSource | None = None
        self.trail = BreadcrumbTrail()
        self.events: list[Event] = []
        self.cruise_override_mps: float | None = None
        self._landed_since_us: int | None = boot_us
        self._flew_since_arming = False
        self._hold_point: tuple[Vec3, float] | None = None
        self._braking: Braking | None = None
        self._follower: PathFollower | None = None
        self._follower_then: FlightMode = FlightMode.LOITER
        self._yaw_target_rad = home.yaw_rad
        self._last_update_us = boot_us
        self._crashed = False

    # ----- requests (one Decision each) -------------------------------------------------

    def prearm_failure(self, landed: bool, now_us: int) -> str | None:
        """Why arming would be refused now, or None (also drives SYS_STATUS's PREARM_CHECK bit)."""
        if self._crashed:
            return "vehicle crashed: restart the autopilot"
        if not landed:
            return "vehicle is not landed"
        if self.mode not in _ARMABLE_MODES:
            return f"arming is not possible in {self.mode.name}: switch to LOITER first"
        if self.mode in (FlightMode.MISSION, FlightMode.OFFBOARD):
            source = self._source_for(self.mode)
            return "no setpoint source" if source is None else source.engage_refusal(now_us)
        return None

    def arm(self, landed: bool, now_us: int, force: bool = False) -> Decision:
        if self.armed:
            return ACCEPT
        reason = None if force else self.prearm_failure(landed, now_us)
        if reason is not None:
            return self._refuse(TEMPORARILY_REJECTED, f"Arming denied: {reason}", now_us)
        self.armed = True
        self.trail.clear()
        self._flew_since_arming = False
        self._landed_since_us = now_us if landed else None
        self._event(now_us, Severity.INFO, "Armed" + (" (forced)" if force else ""))
        return ACCEPT

    def disarm(self, landed: bool, now_us: int, force: bool = False, why: str = "by command") -> Decision:
        if not self.armed:
            return ACCEPT
        if not landed and not force:
            return self._refuse(TEMPORARILY_REJECTED, "Disarming denied: not landed (force to kill)", now_us)
        self.armed = False
        self._follower = None
        self._braking = None
        if self.mode in (FlightMode.TAKEOFF, FlightMode.LAND, FlightMode.RTL):
            self.mode = FlightMode.LOITER
        self._event(now_us, Severity.INFO, f"Disarmed {why}")
        return ACCEPT

    def set_mode(self, mode: FlightMode, state: QuadState, landed: bool, now_us: int) -> Decision:
        """DO_SET_MODE / SET_MODE: the checks PX4 makes, then the mode's entry action."""
        if mode is self.mode:
            return ACCEPT
        if mode in _MANUAL_INPUT_MODES or mode is FlightMode.READY:
            return self._refuse(TEMPORARILY_REJECTED, f"{mode.name} needs manual control input, which treehop has none of", now_us)
        if mode in (FlightMode.MISSION, FlightMode.OFFBOARD):
            source = self._source_for(mode)
            reason = "not available in this autopilot yet" if source is None else source.engage_refusal(now_us)
            if reason is not None:
                return self._refuse(TEMPORARILY_REJECTED, f"{mode.name} denied: {reason}", now_us)
        if mode is FlightMode.TAKEOFF:
            return self.takeoff(None, state, landed, now_us)
        if mode is FlightMode.RTL:
            return self.return_home(state, landed, now_us)
        self._enter(mode, state, now_us)
        return ACCEPT

    def takeoff(self, height_m: float | None, state: QuadState, landed: bool, now_us: int) -> Decision:
        """Climb vertically to `height_m` above home (MIS_TAKEOFF_ALT when None), then LOITER."""
        if not self.armed:
            return self._refuse(TEMPORARILY_REJECTED, "Takeoff denied: arm first", now_us)
        height = self._params.get("MIS_TAKEOFF_ALT") if height_m is None else height_m
        if not math.isfinite(height) or height <= 0.0:
            return self._refuse(DENIED, f"Takeoff denied: height {height} m must be positive", now_us)
        n, e, d = state.pos_ned_m
        target_d = min(d, self.home.pos_ned_m[2] - height)
        self._yaw_target_rad = yaw_of(state)
        self._braking = None
        self._fly([(n, e, d), (n, e, target_d)], self._params.get("MPC_TKO_SPEED"), FlightMode.LOITER)
        self.mode = FlightMode.TAKEOFF
        self._event(now_us, Severity.INFO, f"Takeoff to {height:.2f} m above home")
        return ACCEPT

    def land(self, state: QuadState, now_us: int) -> Decision:
        """AUTO.LAND is always allowed, as in PX4."""
        self._enter(FlightMode.LAND, state, now_us)
        return ACCEPT

    def return_home(self, state: QuadState, landed: bool, now_us: int) -> Decision:
        """AUTO.RTL: back along the breadcrumb trail, or climb-and-return without one, then land."""
        if not self.armed or landed:
            self.mode = FlightMode.RTL
            return ACCEPT
        start = self._brake(state, now_us)
        path = self._up_to_home(self.trail.return_path(start))
        if len(self.trail) == 0 or self.trail.overflowed or path is None:
            path = self._climb_and_return_path(start)
            self._event(now_us, Severity.WARNING, "RTL: no usable breadcrumb trail, climbing to RTL_RETURN_ALT and returning direct")
        else:
            self._event(now_us, Severity.INFO, f"RTL: returning along the flown path ({len(path)} breadcrumbs)")
        self._yaw_target_rad = yaw_of(state)
        self._fly(path, self._cruise_mps(), FlightMode.LAND)
        self.mode = FlightMode.RTL
        return ACCEPT

    def reposition(self, target_ned_m: Vec3, yaw_rad: float, state: QuadState, landed: bool, now_us: int) -> Decision:
        """DO_REPOSITION: fly straight to the target and hold there (in LOITER, as PX4)."""
        if not self.armed or landed:
            return self._refuse(TEMPORARILY_REJECTED, "Reposition denied: take off first", now_us)
        self._yaw_target_rad = yaw_rad if math.isfinite(yaw_rad) else yaw_of(state)
        self._fly([self._brake(state, now_us), target_ned_m], self._cruise_mps(), FlightMode.LOITER)
        self.mode = FlightMode.LOITER
        return ACCEPT

    def set_cruise_speed(self, speed_mps: float | None) -> None:
        """DO_CHANGE_SPEED: the speed of returns and repositions from now on (None = the parameter)."""
        self.cruise_override_mps = speed_mps
        if self._follower is not None and self.mode is not FlightMode.TAKEOFF:
            self._follower.set_cruise_speed(self._cruise_mps())

    # ----- the control tick ---------------------------------------------------------------

    def update(self, state: QuadState, landed: bool, crashed: bool, now_us: int) -> TrajectorySetpoint | None:
        """The setpoint to fly now, or None for motors idle (disarmed, or armed on the ground)."""
        dt_s = max(0.0, (now_us - self._last_update_us) * 1e-6)
        self._last_update_us = now_us
        if crashed and not self._crashed:
            self._crashed = True
            self.disarm(landed, now_us, force=True, why="after a crash")
        self._track_landing(landed, now_us)
        if not self.armed:
            return None
        if self._hold_point is None:
            self._hold_point = (state.pos_ned_m, yaw_of(state))
        if not landed or self.mode is FlightMode.TAKEOFF:
            self.trail.record(state.pos_ned_m)
        if self.mode in (FlightMode.MISSION, FlightMode.OFFBOARD):
            return self._source_setpoint(state, now_us)
        if self._braking is not None:
            if not self._braking.done(now_us):
                return self._braking_setpoint(now_us)
            self._braking = None
        if self._follower is not None:
            return self._follow(state, dt_s, now_us)
        if landed:
            return None
        if self.mode is FlightMode.LAND:
            return self._land_setpoint()
        return self._hold_setpoint()

    def _track_landing(self, landed: bool, now_us: int) -> None:
        """Auto-disarm: COM_DISARM_PRFLT after arming without takeoff, COM_DISARM_LAND after landing."""
        if not landed:
            self._landed_since_us = None
            self._flew_since_arming = self._flew_since_arming or self.armed
            return
        if self._landed_since_us is None:
            self._landed_since_us = now_us
        if not self.armed or self.mode is FlightMode.TAKEOFF:
            return
        limit_s = self._params.get("COM_DISARM_LAND" if self._flew_since_arming else "COM_DISARM_PRFLT")
        if limit_s > 0.0 and now_us - self._landed_since_us >= limit_s * 1e6:
            self.disarm(True, now_us, why="automatically (landed)" if self._flew_since_arming else "automatically (no takeoff)")

    def _source_setpoint(self, state: QuadState, now_us: int) -> TrajectorySetpoint | None:
        source = self._source_for(self.mode)
        setpoint = None if source is None else source.setpoint(state, now_us)
        if setpoint is None:
            self._event(now_us, Severity.CRITICAL, f"Failsafe: {self.mode.name} setpoints lost, holding position")
            self._enter(FlightMode.LOITER, state, now_us)
            return self._hold_setpoint()
        return setpoint

    def _follow(self, state: QuadState, dt_s: float, now_us: int) -> TrajectorySetpoint:
        """Fly the path; at its end switch to the follow-up mode, holding (or landing at) the end point."""
        follower = self._follower
        pos, vel = follower.update(state.pos_ned_m, dt_s)
        if follower.done:
            self._follower = None
            then = self._follower_then
            if self.mode is FlightMode.TAKEOFF:
                self._event(now_us, Severity.INFO, "Takeoff complete, holding")
            self.mode = then
            if then is FlightMode.LAND:
                return self._land_setpoint()
        return TrajectorySetpoint(pos, vel, yaw_rad=self._yaw_target_rad)

    def _braking_setpoint(self, now_us: int) -> TrajectorySetpoint:
        """On the way to the stopping point, turning to the heading the mode will hold."""
        ref = self._braking.at(now_us)
        return TrajectorySetpoint(ref.pos_ned_m, ref.vel_ned_mps, ref.acc_ned_mps2, yaw_rad=self._hold_point[1])

    def _hold_setpoint(self) -> TrajectorySetpoint:
        pos, yaw = self._hold_point
        return TrajectorySetpoint.hold(pos, yaw)

    def _land_setpoint(self) -> TrajectorySetpoint:
        (n, e, _), yaw = self._hold_point
        return TrajectorySetpoint((n, e, NAN), (NAN, NAN, self._params.get("MPC_LAND_SPEED")), yaw_rad=yaw)

    # ----- helpers ------------------------------------------------------------------------

    def _enter(self, mode: FlightMode, state: QuadState, now_us: int) -> None:
        self._follower = None
        self._braking = None
        stop = state.pos_ned_m if mode in (FlightMode.MISSION, FlightMode.OFFBOARD) else self._brake(state, now_us)
        self._hold_point = (stop, yaw_of(state))
        if mode is not self.mode:
            self._event(now_us, Severity.INFO, f"Mode {mode.name}")
        self.mode = mode

    def _brake(self, state: QuadState, now_us: int) -> Vec3:
        """Start the smooth stop from the vehicle's motion (a mode entered at speed); returns the stopping point."""
        get = self._params.get
        acc = max(get("TH_BRAKE_ACC"), get("MPC_ACC_HOR"))
        self._braking = Braking(state.pos_ned_m, state.vel_ned_mps, state.acc_ned_mps2, acc, get("MPC_JERK_AUTO"),
                                now_us)
        return self._braking.stop_ned_m

    def _fly(self, path: list[Vec3], speed_mps: float, then: FlightMode) -> None:
        """Start following `path`; afterwards `then`, at the path's end and the current yaw target."""
        get = self._params.get
        self._follower = PathFollower(path, speed_mps, _HORIZONTAL_ACCEL_MPS2, get("MPC_Z_VEL_MAX_UP"), get("MPC_Z_VEL_MAX_DN"))
        self._follower_then = then
        self._hold_point = (path[-1], self._yaw_target_rad)

    def _cruise_mps(self) -> float:
        return self.cruise_override_mps if self.cruise_override_mps is not None else self._params.get("MPC_XY_CRUISE")

    def _up_to_home(self, path: list[Vec3]) -> list[Vec3] | None:
        """The return path as far as it first comes above home, ending straight above home (None: never).

        The rest of the trail is the takeoff climb; the vehicle lands from there instead.
        """
        hn, he, _ = self.home.pos_ned_m
        for k, (n, e, d) in enumerate(path):
            if math.hypot(n - hn, e - he) <= _RTL_HOME_TOLERANCE_M:
                return [*path[: k + 1], (hn, he, d)]
        return None

    def _climb_and_return_path(self, pos_ned_m: Vec3) -> list[Vec3]:
        hn, he, hd = self.home.pos_ned_m
        n, e, d = pos_ned_m
        return_d = max(self._ceiling_down_m, min(d, hd - self._params.get("RTL_RETURN_ALT")))
        return [pos_ned_m, (n, e, return_d), (hn, he, return_d)]

    def _source_for(self, mode: FlightMode) -> SetpointSource | None:
        return {FlightMode.MISSION: self.mission, FlightMode.OFFBOARD: self.offboard}.get(mode)

    def _refuse(self, result: int, reason: str, now_us: int) -> Decision:
        self._event(now_us, Severity.CRITICAL, reason)
        return Decision(result, reason)

    def _event(self, now_us: int, severity: Severity, text: str) -> None:
        self.events.append(Event(now_us, severity, text))

    def drain_events(self) -> list[Event]:
        events, self.events = self.events, []
        return events
