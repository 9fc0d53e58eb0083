"""The flight commands PX4's Commander handles: arm, takeoff, land, return, modes, reposition, orbit, speed,
home, termination and the mission commands (pure). Each takes a Command and returns a
Decision. A position target outside the geofence (the world's walls, GF_MAX_*, the uploaded fence) is DENIED
with the limit it would cross."""

import math
from collections.abc import Callable
from typing import Protocol

from autopilot.commander import Commander
from autopilot.commands import Command, Handler
from autopilot.flight_area import TargetArea
from autopilot.navigator.mode import yaw_of
from autopilot.navigator.navigator import Navigator
from autopilot.navigator.orbit import OrbitRequest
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
)
from sim.quadrotor import QuadState

_FORCE_MAGIC = (21196.0, 2989.0)  # PX4 / MAVSDK force value, QGC's force-arm value
_ALTITUDE_RANGE_M = (-500.0, 10_000.0)  # AMSL; anything outside is a mistake, not a place
_GLOBAL_AMSL_FRAMES = AMSL_FRAMES
_GLOBAL_RELATIVE_FRAMES = RELATIVE_ALT_FRAMES | TERRAIN_ALT_FRAMES


class MissionCommands(Protocol):
    """MISSION_START and DO_SET_MISSION_CURRENT, as the mission component answers them."""

    def on_command(self, cmd: Command, now_us: int) -> Decision: ...


class FlightCommands:
    """Handlers for arming, takeoff, land, return, modes, reposition, speed, home and termination.

    `sensed()` gives the vehicle's state and landed flag now; `home_changed(home)` is told when
    DO_SET_HOME moves the home (the commander keeps it, telemetry announces it). `area` (None: no
    check) is where position targets may lie.
    """

    def __init__(self, commander: Commander, navigator: Navigator, params: ParamStore, origin: LocalProjection,
                 sensed: Callable[[], tuple[QuadState, bool]], home_changed: Callable[[Home], None],
                 area: TargetArea | None = None) -> None:
        self._area = area
        self._commander = commander
        self._navigator = navigator
        self._params = params
        self._origin = origin
        self._sensed = sensed
        self._home_changed = home_changed
        self._mission: MissionCommands | None = None

    def attach_mission(self, mission: MissionCommands) -> None:
        self._mission = mission

    def handlers(self) -> dict[int, Handler]:
        return {
            MavCmd.COMPONENT_ARM_DISARM: self.arm_disarm,
            MavCmd.NAV_TAKEOFF: self.takeoff,
            MavCmd.NAV_LAND: self.land,
            MavCmd.NAV_RETURN_TO_LAUNCH: self.return_to_launch,
            MavCmd.DO_SET_MODE: self.set_mode,
            MavCmd.DO_REPOSITION: self.reposition,
            MavCmd.DO_ORBIT: self.orbit,
            MavCmd.DO_CHANGE_SPEED: self.change_speed,
            MavCmd.DO_SET_HOME: self.set_home,
            MavCmd.DO_FLIGHTTERMINATION: self.terminate,
            MavCmd.MISSION_START: self.mission_command,
            MavCmd.DO_SET_MISSION_CURRENT: self.mission_command,
        }

    def arm_disarm(self, cmd: Command, now_us: int) -> Decision:
        state, landed = self._sensed()
        force = cmd.param(2, 0.0) in _FORCE_MAGIC
        if cmd.param(1) == 1.0:
            return self._commander.arm(landed, now_us, force=force)
        if cmd.param(1) == 0.0:
            return self._commander.disarm(landed, now_us, force=force)
        return Decision(MavResult.DENIED, "COMPONENT_ARM_DISARM: p1 must be 1 (arm) or 0 (disarm)")

    def takeoff(self, cmd: Command, now_us: int) -> Decision:
        """p7 is the altitude AMSL, as in PX4; a value at or below home is read as a height above home
        (what MAVProxy's `takeoff H` sends). NaN: MIS_TAKEOFF_ALT."""
        state, landed = self._sensed()
        altitude = cmd.param(7)
        height = None
        if not math.isnan(altitude):
            home_amsl_m = self._origin.ref_alt_m - self._commander.home.pos_ned_m[2]
            height = altitude - home_amsl_m if altitude > home_amsl_m else altitude
        return self._commander.takeoff(height, state, landed, now_us)

    def land(self, cmd: Command, now_us: int) -> Decision:
        state, _ = self._sensed()
        return self._commander.land(state, now_us)

    def return_to_launch(self, cmd: Command, now_us: int) -> Decision:
        state, landed = self._sensed()
        return self._commander.return_home(state, landed, now_us)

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
        state, landed = self._sensed()
        return self._commander.set_mode(mode, state, landed, now_us)

    def reposition(self, cmd: Command, now_us: int) -> Decision:
        """DO_REPOSITION: p4 yaw (rad, NaN = keep), lat/lon/alt in p5-p7 (or x/y/z of COMMAND_INT)."""
        state, landed = self._sensed()
        target = self._global_target(cmd, "DO_REPOSITION")
        if isinstance(target, Decision):
            return target
        outside = self._area.point_problem(target) if self._area is not None else None
        if outside is not None:
            return self._commander.deny(f"Reposition denied: the target is {outside}", now_us)
        speed = cmd.param(1, -1.0)
        if speed > 0.0:
            self._navigator.set_cruise_speed(speed)
        return self._commander.reposition(target, cmd.param(4), state, landed, now_us)

    def orbit(self, cmd: Command, now_us: int) -> Decision:
        """MAV_CMD_DO_ORBIT: p1 radius m (signed: positive clockwise), p2 speed m/s, p3 ORBIT_YAW_BEHAVIOUR,
        p5-p7 the centre. The altitude is AMSL in every global frame: PX4's FlightTaskOrbit reads p7 so, and
        MAVSDK's do_orbit relies on it (COMMAND_INT in MAV_FRAME_GLOBAL_RELATIVE_ALT with its absolute
        altitude). NaN keeps the orbit's value; the circle must lie inside the world."""
        state, landed = self._sensed()
        centre = self._global_point(cmd, "DO_ORBIT", altitude_amsl=True)
        if isinstance(centre, Decision):
            return centre
        radius_m = cmd.param(1)
        if self._area is not None:
            # the radius the orbit will fly (PX4's clip to [1 m, MC_ORBIT_RAD_MAX]; NaN: its 1 m on entry)
            reach_m = 1.0
            if math.isfinite(radius_m):
                reach_m = min(max(abs(radius_m), 1.0), self._params.get("MC_ORBIT_RAD_MAX"))
            here = state.pos_ned_m
            n, e, d = (here[i] if math.isnan(centre[i]) else centre[i] for i in range(3))
            outside = self._area.circle_problem((n, e, d), reach_m)
            if outside is not None:
                return self._commander.deny(f"Orbit denied: the {reach_m:g} m circle is {outside}", now_us)
        request = OrbitRequest(radius_m, cmd.param(2), cmd.param(3), centre)
        return self._commander.orbit(request, state, landed, now_us)

    def _global_target(self, cmd: Command, name: str) -> tuple[float, float, float] | Decision:
        """The NED target (m from the map origin) of a global-position command; unset fields keep the current value."""
        point = self._global_point(cmd, name)
        if isinstance(point, Decision):
            return point
        here = self._sensed()[0].pos_ned_m
        n, e, d = (here[i] if math.isnan(point[i]) else point[i] for i in range(3))
        return (n, e, d)

    def _global_point(self, cmd: Command, name: str,
                      altitude_amsl: bool = False) -> tuple[float, float, float] | Decision:
        """The NED point (m from the map origin) p5-p7 give, NaN where unset, or the refusal of command `name`
        (a frame that is not global, a position not on Earth). `altitude_amsl`: p7 is AMSL whatever the frame."""
        frame = MavFrame.GLOBAL if cmd.frame is None else cmd.frame
        if frame not in _GLOBAL_AMSL_FRAMES and frame not in _GLOBAL_RELATIVE_FRAMES:
            return Decision(MavResult.COMMAND_UNSUPPORTED_MAV_FRAME, f"{name}: frame {cmd.frame} is not a global frame")
        problem = _global_position_problem(cmd)
        if problem is not None:
            return Decision(MavResult.DENIED, f"{name}: {problem}")
        scale = 1e-7 if cmd.is_int else 1.0
        lat, lon, alt = cmd.param(5) * scale, cmd.param(6) * scale, cmd.param(7)
        n = e = d = math.nan
        if not (math.isnan(lat) or math.isnan(lon)) and (lat, lon) != (0.0, 0.0):
            n, e, _ = self._origin.to_local(lat, lon, 0.0)
        if not math.isnan(alt):
            relative = frame in _GLOBAL_RELATIVE_FRAMES and not altitude_amsl
            d = self._commander.home.pos_ned_m[2] - alt if relative else self._origin.ref_alt_m - alt
        return (n, e, d)

    def change_speed(self, cmd: Command, now_us: int) -> Decision:
        """DO_CHANGE_SPEED: p2 m/s (-1 = back to MPC_XY_CRUISE) for returns and repositions."""
        speed = cmd.param(2)
        if speed == -1.0:
            self._navigator.set_cruise_speed(None)
            return Decision(MavResult.ACCEPTED)
        limit = self._params.get("MPC_XY_VEL_MAX")
        if not 0.0 < speed <= limit:
            return Decision(MavResult.DENIED,
                            f"DO_CHANGE_SPEED: {speed} m/s is outside (0, {limit:g}] (MPC_XY_VEL_MAX)")
        self._navigator.set_cruise_speed(speed)
        return Decision(MavResult.ACCEPTED)

    def set_home(self, cmd: Command, now_us: int) -> Decision:
        """DO_SET_HOME: p1 = 1 uses the current position, else lat/lon/alt AMSL in p5-p7."""
        state, _ = self._sensed()
        if cmd.param(1) == 1.0:
            self._home_changed(Home(state.pos_ned_m, yaw_of(state)))
            return Decision(MavResult.ACCEPTED)
        scale = 1e-7 if cmd.is_int else 1.0
        lat, lon, alt = cmd.param(5) * scale, cmd.param(6) * scale, cmd.param(7)
        if math.isnan(lat) or math.isnan(lon) or math.isnan(alt):
            return Decision(MavResult.DENIED, "DO_SET_HOME: p1 = 0 needs latitude, longitude and altitude")
        problem = _global_position_problem(cmd)
        if problem is not None:
            return Decision(MavResult.DENIED, f"DO_SET_HOME: {problem}")
        self._home_changed(Home(self._origin.to_local(lat, lon, alt), self._commander.home.yaw_rad))
        return Decision(MavResult.ACCEPTED)

    def mission_command(self, cmd: Command, now_us: int) -> Decision:
        """MISSION_START (accepted: AUTO.MISSION) and DO_SET_MISSION_CURRENT, when there is a mission component."""
        if self._mission is None:
            return Decision(MavResult.UNSUPPORTED, "no mission support in this autopilot")
        decision = self._mission.on_command(cmd, now_us)
        if decision.accepted and cmd.command == MavCmd.MISSION_START:
            state, landed = self._sensed()
            return self._commander.set_mode(FlightMode.MISSION, state, landed, now_us)
        return decision

    def terminate(self, cmd: Command, now_us: int) -> Decision:
        """DO_FLIGHTTERMINATION p1 >= 0.5: motors off at once, wherever the vehicle is."""
        state, landed = self._sensed()
        if cmd.param(1, 0.0) >= 0.5:
            self._commander.disarm(landed, now_us, force=True, why="by flight termination")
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
