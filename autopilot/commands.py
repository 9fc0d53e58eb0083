"""COMMAND_LONG / COMMAND_INT: targeting, dispatch, exactly one COMMAND_ACK each, retransmission dedup (pure).

MAVSDK resends an unacknowledged command up to three times with identical contents and the
`confirmation` field left at 0, so a duplicate is recognised by its contents: the same accepted
command with the same parameters from the same sender, arriving within the retransmit window
while the vehicle state its first execution left behind is unchanged. It is answered with the
stored result and not run again. A command for another system or component gets no ACK, as in PX4.
"""

import math
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Protocol

from autopilot.commander import Commander
from autopilot.navigator.mode import yaw_of
from autopilot.params import ParamStore
from autopilot.types import Decision, Home
from sim.geodesy import LocalProjection
from sim.mavlink import (
    AMSL_FRAMES,
    RELATIVE_ALT_FRAMES,
    TERRAIN_ALT_FRAMES,
    FlightMode,
    MavCmd,
    MavFrame,
    MavModeFlag,
    MavResult,
    mavlink,
)
from sim.quadrotor import QuadState

# Commands PX4 also accepts with target_system 0 (evaluate_target_ok).
_BROADCAST_OK = (MavCmd.REQUEST_AUTOPILOT_CAPABILITIES, MavCmd.REQUEST_PROTOCOL_VERSION)


@dataclass(frozen=True, slots=True)
class Command:
    """One received command, COMMAND_LONG or COMMAND_INT, with the link it arrived on.

    For COMMAND_INT, params[4] and params[5] are the raw x and y integers (degrees * 1e7 in
    global frames) and params[6] is z; `frame` is None for COMMAND_LONG.
    """

    command: int
    params: tuple[float, float, float, float, float, float, float]
    frame: int | None
    source_system: int
    source_component: int
    link: int

    @property
    def is_int(self) -> bool:
        return self.frame is not None

    def param(self, index: int, default: float = math.nan) -> float:
        """params[index - 1] (1-based like the spec), `default` when it is NaN."""
        value = self.params[index - 1]
        return default if math.isnan(value) else value


def command_from_message(msg: mavlink.MAVLink_message, link: int) -> Command:
    src_sys, src_comp = msg.get_srcSystem(), msg.get_srcComponent()
    if msg.get_msgId() == mavlink.MAVLINK_MSG_ID_COMMAND_INT:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z)
        return Command(msg.command, params, msg.frame, src_sys, src_comp, link)
    params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
    return Command(msg.command, params, None, src_sys, src_comp, link)


Handler = Callable[[Command, int], Decision]


class FlightContext(Protocol):
    """What the flight-command handlers need from the vehicle."""

    commander: Commander
    store: ParamStore
    origin: LocalProjection

    @property
    def state(self) -> QuadState: ...

    @property
    def landed(self) -> bool: ...

    def set_home(self, home: Home) -> None: ...


@dataclass(slots=True)
class _Executed:
    key: tuple
    decision: Decision
    time_us: int
    state_after: Hashable


class CommandDispatcher:
    """Routes each command to its handler and answers with one COMMAND_ACK.

    `state_token()` returns something that changes whenever the vehicle's arming state or mode
    changes; `retransmit_window_us` is how long (simulated time) a duplicate is recognised.
    Commands in `always_run` (requests for messages) are never treated as duplicates: a client
    repeats them because the answer was lost, so the answer must go out again.
    """

    def __init__(
        self,
        own_system: int,
        own_component: int,
        handlers: dict[int, Handler],
        state_token: Callable[[], Hashable],
        retransmit_window_us: int,
        always_run: frozenset[int] = frozenset(),
    ) -> None:
        self._always_run = always_run
        self._own_system = own_system
        self._own_component = own_component
        self._handlers = handlers
        self._state_token = state_token
        self._window_us = retransmit_window_us
        self._last_by_sender: dict[tuple[int, int], _Executed] = {}
        self.duplicates = 0

    def is_for_me(self, msg: mavlink.MAVLink_message) -> bool:
        system_ok = msg.target_system == self._own_system or (msg.target_system == 0 and msg.command in _BROADCAST_OK)
        return system_ok and msg.target_component in (self._own_component, 0)

    def on_message(self, msg: mavlink.MAVLink_message, link: int, now_us: int) -> mavlink.MAVLink_command_ack_message | None:
        """Handle a COMMAND_LONG or COMMAND_INT; returns its ACK (None when it is not for us)."""
        if not self.is_for_me(msg):
            return None
        command = command_from_message(msg, link)
        sender = (command.source_system, command.source_component)
        key = (command.command, _nan_safe(command.params), command.frame, link)
        previous = self._last_by_sender.get(sender)
        if (
            command.command not in self._always_run
            and previous is not None
            and previous.key == key
            and now_us - previous.time_us <= self._window_us
            and previous.state_after == self._state_token()
        ):
            self.duplicates += 1
            return self._ack(command, previous.decision)
        decision = self._run(command, now_us)
        if decision.accepted:
            self._last_by_sender[sender] = _Executed(key, decision, now_us, self._state_token())
        else:
            # A refused command changed nothing; sent again it is a retry after fixing the cause
            # (TEMPORARILY_REJECTED invites exactly that), so it must run again.
            self._last_by_sender.pop(sender, None)
        return self._ack(command, decision)

    def _run(self, command: Command, now_us: int) -> Decision:
        handler = self._handlers.get(command.command)
        if handler is None:
            return Decision(MavResult.UNSUPPORTED, f"command {command.command} is not supported")
        if any(math.isinf(p) for p in command.params):
            return Decision(MavResult.DENIED, "infinite command parameter")
        return handler(command, now_us)

    def _ack(self, command: Command, decision: Decision) -> mavlink.MAVLink_command_ack_message:
        return mavlink.MAVLink_command_ack_message(
            command=command.command,
            result=decision.result,
            progress=0,
            result_param2=0,
            target_system=command.source_system,
            target_component=command.source_component,
        )


def _nan_safe(params: tuple[float, ...]) -> tuple:
    """Parameters as a comparable key: NaN != NaN, so it is replaced by a marker."""
    return tuple("nan" if math.isnan(p) else p for p in params)


# ----- the flight commands PX4's Commander handles ----------------------------------------

_FORCE_MAGIC = (21196.0, 2989.0)  # PX4 / MAVSDK force value, QGC's force-arm value
_ALTITUDE_RANGE_M = (-500.0, 10_000.0)  # AMSL; anything outside is a mistake, not a place
_GLOBAL_AMSL_FRAMES = AMSL_FRAMES
_GLOBAL_RELATIVE_FRAMES = RELATIVE_ALT_FRAMES | TERRAIN_ALT_FRAMES


class FlightCommands:
    """Handlers for arming, takeoff, land, return, modes, reposition, speed, home and termination.

    `vehicle` gives the commander, the current state, the landed flag, the geodetic projection
    of the map origin and a way to announce a new home (see autopilot.vehicle.Vehicle).
    """

    def __init__(self, vehicle: FlightContext) -> None:
        self._v = vehicle

    def handlers(self) -> dict[int, Handler]:
        return {
            MavCmd.COMPONENT_ARM_DISARM: self.arm_disarm,
            MavCmd.NAV_TAKEOFF: self.takeoff,
            MavCmd.NAV_LAND: self.land,
            MavCmd.NAV_RETURN_TO_LAUNCH: self.return_to_launch,
            MavCmd.DO_SET_MODE: self.set_mode,
            MavCmd.DO_REPOSITION: self.reposition,
            MavCmd.DO_CHANGE_SPEED: self.change_speed,
            MavCmd.DO_SET_HOME: self.set_home,
            MavCmd.DO_FLIGHTTERMINATION: self.terminate,
        }

    def arm_disarm(self, cmd: Command, now_us: int) -> Decision:
        v = self._v
        force = cmd.param(2, 0.0) in _FORCE_MAGIC
        if cmd.param(1) == 1.0:
            return v.commander.arm(v.landed, now_us, force=force)
        if cmd.param(1) == 0.0:
            return v.commander.disarm(v.landed, now_us, force=force)
        return Decision(MavResult.DENIED, "COMPONENT_ARM_DISARM: p1 must be 1 (arm) or 0 (disarm)")

    def takeoff(self, cmd: Command, now_us: int) -> Decision:
        """p7 is the altitude AMSL, as in PX4; a value at or below home is read as a height above home
        (what MAVProxy's `takeoff H` sends). NaN: MIS_TAKEOFF_ALT."""
        v = self._v
        altitude = cmd.param(7)
        height = None
        if not math.isnan(altitude):
            home_amsl_m = v.origin.ref_alt_m - v.commander.home.pos_ned_m[2]
            height = altitude - home_amsl_m if altitude > home_amsl_m else altitude
        return v.commander.takeoff(height, v.state, v.landed, now_us)

    def land(self, cmd: Command, now_us: int) -> Decision:
        return self._v.commander.land(self._v.state, now_us)

    def return_to_launch(self, cmd: Command, now_us: int) -> Decision:
        return self._v.commander.return_home(self._v.state, self._v.landed, now_us)

    def set_mode(self, cmd: Command, now_us: int) -> Decision:
        return self.set_mode_bits(int(cmd.param(1, 0.0)), int(cmd.param(2, 0.0)), int(cmd.param(3, 0.0)), now_us)

    def set_mode_bits(self, base_mode: int, main: int, sub: int, now_us: int) -> Decision:
        """DO_SET_MODE and the SET_MODE message: PX4 main/sub when the custom-mode bit is set,
        else the base-mode AUTO bit means MISSION."""
        if base_mode & MavModeFlag.CUSTOM_MODE_ENABLED:
            mode = FlightMode.from_px4(main, sub)
        elif base_mode & MavModeFlag.AUTO_ENABLED:
            mode = FlightMode.MISSION
        else:
            mode = None
        if mode is None:
            return Decision(MavResult.DENIED, f"no PX4 mode for base {base_mode}, main {main}, sub {sub}")
        v = self._v
        return v.commander.set_mode(mode, v.state, v.landed, now_us)

    def reposition(self, cmd: Command, now_us: int) -> Decision:
        """DO_REPOSITION: p4 yaw (rad, NaN = keep), lat/lon/alt in p5-p7 (or x/y/z of COMMAND_INT)."""
        v = self._v
        target = self._global_target(cmd)
        if target is None:
            return Decision(MavResult.COMMAND_UNSUPPORTED_MAV_FRAME, f"DO_REPOSITION: frame {cmd.frame} is not a global frame")
        problem = _global_position_problem(cmd)
        if problem is not None:
            return Decision(MavResult.DENIED, f"DO_REPOSITION: {problem}")
        speed = cmd.param(1, -1.0)
        if speed > 0.0:
            v.commander.set_cruise_speed(speed)
        return v.commander.reposition(target, cmd.param(4), v.state, v.landed, now_us)

    def _global_target(self, cmd: Command) -> tuple[float, float, float] | None:
        """The NED target (m from the map origin) of a global-position command; unset fields keep the current value."""
        v = self._v
        frame = MavFrame.GLOBAL if cmd.frame is None else cmd.frame
        if frame not in _GLOBAL_AMSL_FRAMES and frame not in _GLOBAL_RELATIVE_FRAMES:
            return None
        scale = 1e-7 if cmd.is_int else 1.0
        lat, lon, alt = cmd.param(5) * scale, cmd.param(6) * scale, cmd.param(7)
        n, e, d = v.state.pos_ned_m
        if not (math.isnan(lat) or math.isnan(lon)) and (lat, lon) != (0.0, 0.0):
            n, e, _ = v.origin.to_local(lat, lon, 0.0)
        if not math.isnan(alt):
            d = v.commander.home.pos_ned_m[2] - alt if frame in _GLOBAL_RELATIVE_FRAMES else v.origin.ref_alt_m - alt
        return (n, e, d)

    def change_speed(self, cmd: Command, now_us: int) -> Decision:
        """DO_CHANGE_SPEED: p2 m/s (-1 = back to MPC_XY_CRUISE) for returns and repositions."""
        speed = cmd.param(2)
        v = self._v
        if speed == -1.0:
            v.commander.set_cruise_speed(None)
            return Decision(MavResult.ACCEPTED)
        limit = v.store.get("MPC_XY_VEL_MAX")
        if not 0.0 < speed <= limit:
            return Decision(MavResult.DENIED, f"DO_CHANGE_SPEED: {speed} m/s is outside (0, {limit:g}] (MPC_XY_VEL_MAX)")
        v.commander.set_cruise_speed(speed)
        return Decision(MavResult.ACCEPTED)

    def set_home(self, cmd: Command, now_us: int) -> Decision:
        """DO_SET_HOME: p1 = 1 uses the current position, else lat/lon/alt AMSL in p5-p7."""
        v = self._v
        if cmd.param(1) == 1.0:
            v.set_home(Home(v.state.pos_ned_m, yaw_of(v.state)))
            return Decision(MavResult.ACCEPTED)
        scale = 1e-7 if cmd.is_int else 1.0
        lat, lon, alt = cmd.param(5) * scale, cmd.param(6) * scale, cmd.param(7)
        if math.isnan(lat) or math.isnan(lon) or math.isnan(alt):
            return Decision(MavResult.DENIED, "DO_SET_HOME: p1 = 0 needs latitude, longitude and altitude")
        problem = _global_position_problem(cmd)
        if problem is not None:
            return Decision(MavResult.DENIED, f"DO_SET_HOME: {problem}")
        v.set_home(Home(v.origin.to_local(lat, lon, alt), v.commander.home.yaw_rad))
        return Decision(MavResult.ACCEPTED)

    def terminate(self, cmd: Command, now_us: int) -> Decision:
        """DO_FLIGHTTERMINATION p1 >= 0.5: motors off at once, wherever the vehicle is."""
        v = self._v
        if cmd.param(1, 0.0) >= 0.5:
            v.commander.disarm(v.landed, now_us, force=True, why="by flight termination")
        return Decision(MavResult.ACCEPTED)


def _global_position_problem(cmd: Command) -> str | None:
    """Why p5-p7 (x, y, z of COMMAND_INT) are not a position on Earth, or None."""
    scale = 1e-7 if cmd.is_int else 1.0
    lat, lon, alt = cmd.param(5) * scale, cmd.param(6) * scale, cmd.param(7)
    if not math.isnan(lat) and not -90.0 <= lat <= 90.0:
        return f"latitude {lat} is outside [-90, 90]"
    if not math.isnan(lon) and not -180.0 <= lon <= 180.0:
        return f"longitude {lon} is outside [-180, 180]"
    low, high = _ALTITUDE_RANGE_M
    if not math.isnan(alt) and not low <= alt <= high:
        return f"altitude {alt} m is outside [{low:g}, {high:g}]"
    return None
