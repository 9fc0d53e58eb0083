"""The vehicle: simulation, flight control, commander and the MAVLink protocol handlers composed (pure).

`handle(link, msg, now_us)` takes one received message; `step(now_us)` runs one physics step
(commander at COMMANDER_RATE_HZ, flight control and physics every step, telemetry when due).
Everything to send collects in `outbox` as (link index, message) pairs; link None means every
link. Links are numbered as main opens them: 0 the GCS link, 1 the API link, then --out links.

The mission and offboard components plug in with `attach_mission` / `attach_offboard`; until
they are attached, MISSION_* messages get MISSION_ACK UNSUPPORTED, mission commands get
COMMAND_ACK UNSUPPORTED, SET_POSITION_TARGET_* are counted and dropped, and the commander
refuses AUTO.MISSION and OFFBOARD with a reason.
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

from autopilot.commander import Commander
from autopilot.commands import Command, CommandDispatcher, FlightCommands
from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.flight_control import FlightControl
from autopilot.land_detector import LandDetector
from autopilot.navigator.mode import yaw_of
from autopilot.navigator.sources import MissionSource, OffboardSource
from autopilot.param_protocol import ParamProtocol, Refusal, ftp_nak
from autopilot.params import ParamStore
from autopilot.telemetry.battery import BatteryModel
from autopilot.telemetry.messages import VehicleSnapshot, statustext
from autopilot.telemetry.service import TelemetryService
from autopilot.types import Decision, Event, Home
from sim.frames import quat_to_euler
from sim.geodesy import LocalProjection
from sim.mavlink import (
    FlightMode,
    MavCmd,
    MavMissionResult,
    MavResult,
    MavSeverity,
    MavType,
    decode_custom_mode,
    mavlink,
)
from sim.quadrotor import PHYSICS_DT_US, QuadrotorSim, QuadState

COMMANDER_RATE_HZ = 50
_COMMANDER_PERIOD_US = 1_000_000 // COMMANDER_RATE_HZ
_PHYSICS_DT_S = PHYSICS_DT_US * 1e-6
_MOTORS_OFF = (0.0, 0.0, 0.0, 0.0)
# Armed on the ground the rotors spin at idle, far below hover, as PX4's spool-up idle.
_ROTORS_IDLE = (0.05, 0.05, 0.05, 0.05)
_NAN3 = (math.nan, math.nan, math.nan)
_MISSION_MESSAGES = frozenset((
    mavlink.MAVLINK_MSG_ID_MISSION_COUNT, mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT, mavlink.MAVLINK_MSG_ID_MISSION_ITEM,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST,
    mavlink.MAVLINK_MSG_ID_MISSION_ACK, mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL, mavlink.MAVLINK_MSG_ID_MISSION_SET_CURRENT,
))
_OFFBOARD_MESSAGES = frozenset((
    mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED, mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT,
))
_PARAM_MESSAGES = frozenset((
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST, mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ, mavlink.MAVLINK_MSG_ID_PARAM_SET,
))
_MISSION_COMMANDS = (MavCmd.MISSION_START, MavCmd.DO_SET_MISSION_CURRENT)
_REQUEST_COMMANDS = frozenset((
    MavCmd.REQUEST_MESSAGE, MavCmd.REQUEST_AUTOPILOT_CAPABILITIES, MavCmd.GET_HOME_POSITION,
    MavCmd.GET_MESSAGE_INTERVAL, MavCmd.SET_MESSAGE_INTERVAL,
))

Outbound = tuple[int | None, mavlink.MAVLink_message]


@dataclass(frozen=True, slots=True)
class LogSample:
    """One row of the autopilot's time series; NaN where a quantity is not controlled."""

    time_us: int
    pos_ned_m: tuple[float, float, float]
    pos_sp_ned_m: tuple[float, float, float]
    vel_ned_mps: tuple[float, float, float]
    vel_sp_ned_mps: tuple[float, float, float]
    q_wxyz: tuple[float, float, float, float]
    euler_deg: tuple[float, float, float]
    rate_frd_radps: tuple[float, float, float]
    rate_sp_frd_radps: tuple[float, float, float]
    rotor_cmd: tuple[float, float, float, float]
    armed: bool


class MissionComponent(MissionSource, Protocol):
    """The mission store, protocol server and executive, as the vehicle talks to them."""

    def on_message(self, msg: mavlink.MAVLink_message, now_us: int) -> list[mavlink.MAVLink_message]:
        """A MISSION_* message; the replies go back on the link it came from."""

    def on_command(self, cmd: Command, now_us: int) -> Decision:
        """MAV_CMD_MISSION_START (accepted: the vehicle then enters AUTO.MISSION) or DO_SET_MISSION_CURRENT."""

    def tick(self, now_us: int) -> list[mavlink.MAVLink_message]:
        """Retransmissions and MISSION_ITEM_REACHED, sent on every link."""

    def mission_current(self, now_us: int) -> mavlink.MAVLink_message:
        """MISSION_CURRENT as it is now (the telemetry stream sends it at its interval)."""


class OffboardComponent(OffboardSource, Protocol):
    def on_message(self, msg: mavlink.MAVLink_message, now_us: int) -> None:
        """A SET_POSITION_TARGET_* message."""


class Vehicle:
    """One simulated PX4-style vehicle behind MAVLink; see the module docstring."""

    def __init__(self, sim: QuadrotorSim, store: ParamStore, origin: LocalProjection, system_id: int,
                 link_rates_hz: list[Mapping[int, float]], ceiling_down_m: float, retransmit_window_us: int) -> None:
        self.sim = sim
        self.store = store
        self.origin = origin
        self.system_id = system_id
        self.flight_control = FlightControl(store, sim.params)
        self.land_detector = LandDetector(store, sim.params)
        state = sim.state
        self.commander = Commander(store, Home(state.pos_ned_m, yaw_of(state)), ceiling_down_m, state.time_us)
        self.battery = BatteryModel(hover_cmd=sim.params.hover_cmd)
        self.telemetry = TelemetryService(link_rates_hz, self._snapshot, state.time_us)
        self.param_protocol = ParamProtocol(store, system_id, on_refusal=self._param_refused)
        self._flight_commands = FlightCommands(self)
        self.commands = CommandDispatcher(system_id, 1, self._command_handlers(), self._state_token,
                                          retransmit_window_us, _REQUEST_COMMANDS)
        self.mission: MissionComponent | None = None
        self.offboard: OffboardComponent | None = None
        self.setpoint: TrajectorySetpoint | None = None
        self.outbox: list[Outbound] = []
        self.events: list[Event] = []
        self.unhandled_messages = 0
        self.comm_errors = 0
        """Bad datagrams on all links (set by the process shell); SYS_STATUS.errors_comm reports it."""
        self._next_commander_us = state.time_us
        self._handlers = {
            mavlink.MAVLINK_MSG_ID_COMMAND_LONG: self._on_command, mavlink.MAVLINK_MSG_ID_COMMAND_INT: self._on_command,
            mavlink.MAVLINK_MSG_ID_SET_MODE: self._on_set_mode, mavlink.MAVLINK_MSG_ID_HEARTBEAT: self._on_heartbeat,
            mavlink.MAVLINK_MSG_ID_PING: self._on_ping, mavlink.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL: self._on_ftp,
        }

    # ----- wiring seams ---------------------------------------------------------------------

    def attach_mission(self, mission: MissionComponent) -> None:
        self.mission = mission
        self.commander.attach_sources(mission, self.offboard)
        self.telemetry.builders[mavlink.MAVLINK_MSG_ID_MISSION_CURRENT] = lambda snap: mission.mission_current(snap.time_us)

    def attach_offboard(self, offboard: OffboardComponent) -> None:
        self.offboard = offboard
        self.commander.attach_sources(self.mission, offboard)

    # ----- FlightContext for the command handlers -----------------------------------------

    @property
    def state(self) -> QuadState:
        return self.sim.state

    @property
    def landed(self) -> bool:
        return self.land_detector.state.landed

    def set_home(self, home: Home) -> None:
        self.commander.home = home
        self.telemetry.send_now(mavlink.MAVLINK_MSG_ID_HOME_POSITION)

    # ----- input ----------------------------------------------------------------------------

    def handle(self, link: int, msg: mavlink.MAVLink_message, now_us: int) -> None:
        """Act on one received message; replies go to the outbox."""
        msg_id = msg.get_msgId()
        handler = self._handlers.get(msg_id)
        if handler is not None:
            handler(link, msg, now_us)
        elif msg_id in _PARAM_MESSAGES:
            broadcast = msg_id == mavlink.MAVLINK_MSG_ID_PARAM_SET  # PX4 announces every change on all links
            self.outbox.extend((None if broadcast else link, reply) for reply in self.param_protocol.on_message(msg))
        elif msg_id in _MISSION_MESSAGES:
            self._on_mission_message(link, msg, now_us)
        elif msg_id in _OFFBOARD_MESSAGES and self.offboard is not None:
            self.offboard.on_message(msg, now_us)
        else:
            self.unhandled_messages += 1

    def _on_command(self, link: int, msg: mavlink.MAVLink_message, now_us: int) -> None:
        ack = self.commands.on_message(msg, link, now_us)
        self.outbox.extend(self.telemetry.drain())  # a requested message goes out before its ACK
        if ack is not None:
            self.outbox.append((link, ack))
        self._flush_events()

    def _on_set_mode(self, link: int, msg: mavlink.MAVLink_message, now_us: int) -> None:
        """SET_MODE (#11) has no ACK: the next HEARTBEAT shows the outcome."""
        if msg.target_system == self.system_id:
            main, sub = decode_custom_mode(msg.custom_mode)
            self._flight_commands.set_mode_bits(msg.base_mode, main, sub, now_us)
            self._flush_events()

    def _on_heartbeat(self, link: int, msg: mavlink.MAVLink_message, now_us: int) -> None:
        if msg.type == MavType.GCS:
            self.commander.on_gcs_heartbeat(now_us)
            self._flush_events()

    def _on_ping(self, link: int, msg: mavlink.MAVLink_message, now_us: int) -> None:
        if msg.target_system == 0:
            self.outbox.append((link, mavlink.MAVLink_ping_message(msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent())))

    def _on_ftp(self, link: int, msg: mavlink.MAVLink_message, now_us: int) -> None:
        reply = ftp_nak(msg, self.system_id)
        if reply is not None:
            self.outbox.append((link, reply))

    def _on_mission_message(self, link: int, msg: mavlink.MAVLink_message, now_us: int) -> None:
        if self.mission is not None:
            self.outbox.extend((link, reply) for reply in self.mission.on_message(msg, now_us))
        elif msg.get_msgId() != mavlink.MAVLINK_MSG_ID_MISSION_ACK and msg.target_system == self.system_id:
            mission_type = getattr(msg, "mission_type", 0)
            self.outbox.append((link, mavlink.MAVLink_mission_ack_message(
                msg.get_srcSystem(), msg.get_srcComponent(), MavMissionResult.UNSUPPORTED, mission_type)))

    # ----- commands -------------------------------------------------------------------------

    def _command_handlers(self) -> dict:
        t = self.telemetry
        handlers = self._flight_commands.handlers()
        handlers.update({command: t.request_message for command in _REQUEST_COMMANDS})
        handlers[MavCmd.SET_MESSAGE_INTERVAL] = t.set_message_interval
        handlers[MavCmd.GET_MESSAGE_INTERVAL] = t.get_message_interval
        handlers.update({command: self._mission_command for command in _MISSION_COMMANDS})
        return handlers

    def _mission_command(self, cmd: Command, now_us: int) -> Decision:
        if self.mission is None:
            return Decision(MavResult.UNSUPPORTED, "no mission support in this autopilot")
        decision = self.mission.on_command(cmd, now_us)
        if decision.accepted and cmd.command == MavCmd.MISSION_START:
            return self.commander.set_mode(FlightMode.MISSION, self.state, self.landed, now_us)
        return decision

    def _state_token(self) -> tuple[bool, FlightMode]:
        return (self.commander.armed, self.commander.mode)

    def _param_refused(self, refusal: Refusal) -> None:
        self._announce(Event(self.sim.time_us, MavSeverity.WARNING, f"[pm] {refusal.reason}"))

    # ----- the step -------------------------------------------------------------------------

    def step(self, now_us: int) -> None:
        """One physics step ending at now_us + PHYSICS_DT_US.

        The land detector, battery and commander run at COMMANDER_RATE_HZ (PX4 runs its land
        detector at 50 Hz too); flight control and physics every step.
        """
        state = self.sim.state
        if now_us >= self._next_commander_us:
            self._next_commander_us += _COMMANDER_PERIOD_US
            self._sense(state, now_us)
            self._run_commander(state, now_us)
        if self.commander.armed and self.setpoint is not None:
            rotors = self.flight_control.update(state, self.setpoint, now_us)
        else:
            rotors = _ROTORS_IDLE if self.commander.armed else _MOTORS_OFF
        self.sim.step(rotors, _PHYSICS_DT_S)
        self.telemetry.update(now_us)
        if self.telemetry.outbox:
            self.outbox.extend(self.telemetry.drain())
        if self.param_protocol.streaming:
            self.outbox.extend((None, msg) for msg in self.param_protocol.tick())
        if self.mission is not None:
            self.outbox.extend((None, msg) for msg in self.mission.tick(now_us))

    def _sense(self, state: QuadState, now_us: int) -> None:
        flying = self.commander.armed and self.setpoint is not None
        thrust = self.flight_control.snapshot.thrust_norm if flying else 0.0
        descent_sp_mps = self.setpoint.vel_ned_mps[2] if flying else 0.0
        self.land_detector.update(state, thrust, descent_sp_mps, now_us)
        self.battery.update(state.rotor_cmd, self.commander.armed, _COMMANDER_PERIOD_US * 1e-6)

    def _run_commander(self, state: QuadState, now_us: int) -> None:
        previous = self.setpoint
        self.setpoint = self.commander.update(state, self.landed, self.sim.crash, now_us)
        if previous is None and self.setpoint is not None:
            self.flight_control.reset()
        self._flush_events()

    def _flush_events(self) -> None:
        for event in self.commander.drain_events():
            self._announce(event)

    def _announce(self, event: Event) -> None:
        self.events.append(event)
        self.outbox.extend((None, msg) for msg in statustext(int(event.severity), event.text))

    def drain_outbox(self) -> list[Outbound]:
        out, self.outbox = self.outbox, []
        return out

    def drain_events(self) -> list[Event]:
        events, self.events = self.events, []
        return events

    # ----- reporting ------------------------------------------------------------------------

    def _snapshot(self) -> VehicleSnapshot:
        c = self.commander
        landed = self.landed
        return VehicleSnapshot(
            time_us=self.sim.time_us, system_id=self.system_id, state=self.sim.state, armed=c.armed, mode=c.mode,
            landed=landed, failsafe=c.link_lost, crashed=self.sim.crash is not None,
            prearm_ok=c.prearm_failure(landed, self.sim.time_us) is None, home=c.home, origin=self.origin,
            battery=self.battery.state, comm_errors=self.comm_errors,
        )

    def log_sample(self) -> LogSample:
        """The current row of the Rerun time series."""
        s = self.sim.state
        sp = self.setpoint
        control = self.flight_control.snapshot
        return LogSample(
            time_us=s.time_us, pos_ned_m=s.pos_ned_m, pos_sp_ned_m=sp.pos_ned_m if sp else _NAN3,
            vel_ned_mps=s.vel_ned_mps, vel_sp_ned_mps=control.vel_sp_ned_mps if sp else _NAN3,
            q_wxyz=s.q_wxyz, euler_deg=tuple(math.degrees(a) for a in quat_to_euler(s.q_wxyz)),
            rate_frd_radps=s.rate_frd_radps, rate_sp_frd_radps=control.rate_sp_frd_radps if sp else _NAN3,
            rotor_cmd=s.rotor_cmd, armed=self.commander.armed,
        )
