"""The navigator: runs the active flight mode's setpoint logic, as PX4's Navigator runs its NavigatorModes (pure).

The commander decides which mode runs (it calls one of the start methods); the navigator flies
it and hands back, with each setpoint, what the mode asks for: a follow-up mode once it is done
(take-off -> LOITER, return -> LAND, a mission's RTL item -> RTL) or that its source is lost.
"""

from dataclasses import dataclass

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.types import Event, Home, OrbitStatus, ParamReader, Vec3
from sim.mavlink import FlightMode
from sim.quadrotor import QuadState

from .breadcrumbs import BreadcrumbTrail
from .descend import Descend
from .land import Land
from .loiter import Loiter
from .mode import FollowUp, NavigatorMode
from .orbit import Orbit, OrbitRequest
from .reposition import Reposition
from .rtl import ReturnToLaunch
from .sources import Mission, MissionSource, Offboard, OffboardSource
from .takeoff import Takeoff


@dataclass(frozen=True, slots=True)
class NavigatorOutput:
    """One tick: the setpoint (None: motors idle), and the active mode's request, if it has one."""

    setpoint: TrajectorySetpoint | None
    follow_up: FollowUp | None = None
    source_lost: bool = False


class Navigator:
    """`ceiling_down_m`: the highest point (smallest NED down, m) a climb-and-return may reach."""

    def __init__(self, params: ParamReader, ceiling_down_m: float) -> None:
        self._params = params
        self._ceiling_down_m = ceiling_down_m
        self._trail = BreadcrumbTrail()
        self._cruise_override_mps: float | None = None
        self._mission: MissionSource | None = None
        self._offboard: OffboardSource | None = None
        self._mode: NavigatorMode | None = None

    def attach_sources(self, mission: MissionSource | None, offboard: OffboardSource | None) -> None:
        self._mission, self._offboard = mission, offboard

    def engage_refusal(self, mode: FlightMode, now_us: int, without_source: str) -> str | None:
        """Why MISSION or OFFBOARD cannot engage now (`without_source` when it has none; None: it can).
        None for every other mode."""
        if mode not in (FlightMode.MISSION, FlightMode.OFFBOARD):
            return None
        source = self._mission if mode is FlightMode.MISSION else self._offboard
        return without_source if source is None else source.engage_refusal(now_us)

    # ----- starting a mode (the commander's choice) ------------------------------------------

    def start(self, mode: FlightMode, state: QuadState, now_us: int, home: Home) -> Event | None:
        """Enter `mode` from the present motion: LOITER/POSCTL, LAND, RTL, ORBIT, MISSION or OFFBOARD."""
        if mode is FlightMode.RTL:
            return self._run(ReturnToLaunch(self._params, home, self._trail, self.cruise_mps, self._ceiling_down_m),
                             state, now_us)
        if mode is FlightMode.LAND:
            return self._run(Land(self._params), state, now_us)
        if mode is FlightMode.ORBIT:
            return self._run(Orbit(self._params, OrbitRequest()), state, now_us)
        if mode is FlightMode.MISSION and self._mission is not None:
            return self._run(Mission(self._mission), state, now_us)
        if mode is FlightMode.OFFBOARD and self._offboard is not None:
            return self._run(Offboard(self._offboard), state, now_us)
        return self._run(Loiter(self._params), state, now_us)

    def continue_with(self, follow_up: FollowUp, state: QuadState, now_us: int) -> None:
        """A finished mode's follow-up: hold or land where it ended."""
        at = None if follow_up.hold_ned_m is None else (follow_up.hold_ned_m, follow_up.yaw_rad)
        mode = Land(self._params, at) if follow_up.mode is FlightMode.LAND else Loiter(self._params, at)
        self._run(mode, state, now_us)

    def descend(self, state: QuadState, now_us: int) -> None:
        """The landing without a horizontal position (the position-loss failsafe)."""
        self._run(Descend(self._params), state, now_us)

    def takeoff(self, target_down_m: float, state: QuadState, now_us: int) -> None:
        self._run(Takeoff(self._params, target_down_m), state, now_us)

    def reposition(self, target_ned_m: Vec3, yaw_rad: float, state: QuadState, now_us: int) -> None:
        self._run(Reposition(self._params, target_ned_m, yaw_rad, self.cruise_mps), state, now_us)

    def orbit(self, request: OrbitRequest, state: QuadState, now_us: int) -> None:
        """MAV_CMD_DO_ORBIT: a new orbit, or new values for the one under way."""
        if isinstance(self._mode, Orbit):
            self._mode.command(request)
        else:
            self._run(Orbit(self._params, request), state, now_us)

    @property
    def orbit_status(self) -> OrbitStatus | None:
        """The orbit being flown (ORBIT_EXECUTION_STATUS), or None."""
        return self._mode.status if isinstance(self._mode, Orbit) else None

    def clear_trail(self) -> None:
        """Armed: the breadcrumb trail starts again."""
        self._trail.clear()

    def stop(self) -> None:
        """Disarmed: nothing runs; the next arming holds where the vehicle then is."""
        self._mode = None

    # ----- speed, trail ----------------------------------------------------------------------

    @property
    def cruise_mps(self) -> float:
        """The speed of returns and repositions: DO_CHANGE_SPEED's, else MPC_XY_CRUISE."""
        override = self._cruise_override_mps
        return override if override is not None else self._params.get("MPC_XY_CRUISE")

    def set_cruise_speed(self, speed_mps: float | None) -> None:
        """DO_CHANGE_SPEED (None = back to the parameter): also the return or reposition under way."""
        self._cruise_override_mps = speed_mps
        if isinstance(self._mode, (ReturnToLaunch, Reposition)):
            self._mode.set_cruise_speed(self.cruise_mps)

    # ----- the tick --------------------------------------------------------------------------

    def update(self, state: QuadState, landed: bool, now_us: int) -> NavigatorOutput:
        mode = self._mode
        if mode is None:
            mode = Loiter(self._params, brake=False)
            self._run(mode, state, now_us)
        if not landed or isinstance(mode, Takeoff):  # breadcrumbs from the first climb on
            self._trail.record(state.pos_ned_m)
        setpoint = mode.setpoint(state, landed, now_us)
        lost = setpoint is None and isinstance(mode, (Mission, Offboard))
        return NavigatorOutput(setpoint, mode.finished, lost)

    def _run(self, mode: NavigatorMode, state: QuadState, now_us: int) -> Event | None:
        self._mode = mode
        return mode.activate(state, now_us)
