"""MavlinkReceiver: routes each received message to the part that handles it, as PX4's mavlink_receiver (pure).

COMMAND_LONG / COMMAND_INT go to the command dispatcher (a message a command requests goes out
before its ACK); SET_MODE is decoded into PX4's main and sub mode; a GCS HEARTBEAT feeds the
commander's data-link monitor; PING is answered; a TIMESYNC request is answered with our time
(PX4's timesync.cpp); FILE_TRANSFER_PROTOCOL gets a NAK (there are
no files); PARAM_* go to the parameter protocol (a PARAM_SET's echo to every link, as PX4);
MISSION_* to the mission component (MISSION_ACK UNSUPPORTED without one); SET_POSITION_TARGET_*
to the offboard input (a refusal's STATUSTEXT to every link). `handle` returns the replies as
(link, message) pairs, link None meaning every link; anything else is counted in `unhandled`. The
SenderCheck comes first: what would change the vehicle from a system that is not its GCS is dropped
(mission messages get DENIED).
"""

from typing import Protocol

from autopilot.commander import Commander
from autopilot.commands import CommandDispatcher
from autopilot.flight_commands import FlightCommands
from autopilot.param_protocol import ParamProtocol, ftp_nak
from autopilot.sender_check import CONTROL_MESSAGES, SenderCheck
from autopilot.telemetry.service import TelemetryService
from sim.mavlink import MAVLinkMessage, MavMissionResult, MavMissionType, decode_custom_mode, mavlink

Outbound = tuple[int | None, MAVLinkMessage]

_MISSION_MESSAGES = frozenset((
    mavlink.MAVLINK_MSG_ID_MISSION_COUNT, mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT, mavlink.MAVLINK_MSG_ID_MISSION_ITEM,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_INT, mavlink.MAVLINK_MSG_ID_MISSION_REQUEST,
    mavlink.MAVLINK_MSG_ID_MISSION_REQUEST_LIST, mavlink.MAVLINK_MSG_ID_MISSION_ACK,
    mavlink.MAVLINK_MSG_ID_MISSION_CLEAR_ALL, mavlink.MAVLINK_MSG_ID_MISSION_SET_CURRENT,
))
_OFFBOARD_MESSAGES = frozenset((
    mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED, mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT,
))
_PARAM_MESSAGES = frozenset((
    mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST, mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ,
    mavlink.MAVLINK_MSG_ID_PARAM_SET,
))


class MissionMessages(Protocol):
    def on_message(self, msg: MAVLinkMessage, now_us: int) -> list[MAVLinkMessage]: ...


class OffboardMessages(Protocol):
    def on_message(self, msg: MAVLinkMessage, now_us: int) -> list[MAVLinkMessage]: ...


class MavlinkReceiver:
    def __init__(self, system_id: int, commander: Commander, commands: CommandDispatcher,
                 flight_commands: FlightCommands, params: ParamProtocol, telemetry: TelemetryService,
                 senders: SenderCheck) -> None:
        self._system_id = system_id
        self._senders = senders
        self._commander = commander
        self._commands = commands
        self._flight_commands = flight_commands
        self._params = params
        self._telemetry = telemetry
        self._mission: MissionMessages | None = None
        self._offboard: OffboardMessages | None = None
        self.unhandled = 0
        self._handlers = {
            mavlink.MAVLINK_MSG_ID_COMMAND_LONG: self._on_command, mavlink.MAVLINK_MSG_ID_COMMAND_INT: self._on_command,
            mavlink.MAVLINK_MSG_ID_SET_MODE: self._on_set_mode, mavlink.MAVLINK_MSG_ID_HEARTBEAT: self._on_heartbeat,
            mavlink.MAVLINK_MSG_ID_PING: self._on_ping, mavlink.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL: self._on_ftp,
            mavlink.MAVLINK_MSG_ID_TIMESYNC: self._on_timesync,
        }

    def handled_ids(self) -> frozenset[int]:
        """Every message id this receiver acts on (the fuzzer's list)."""
        return frozenset(self._handlers) | _PARAM_MESSAGES | _MISSION_MESSAGES | _OFFBOARD_MESSAGES

    def attach(self, mission: MissionMessages | None, offboard: OffboardMessages | None) -> None:
        self._mission, self._offboard = mission, offboard

    def handle(self, link: int, msg: MAVLinkMessage, now_us: int) -> list[Outbound]:
        """Route one received message; returns the replies."""
        msg_id = msg.get_msgId()
        if msg_id in CONTROL_MESSAGES and not self._senders.controls(msg):
            return []
        if msg_id in _MISSION_MESSAGES and not self._senders.controls(msg):
            return self._mission_refusal(link, msg, MavMissionResult.DENIED)
        handler = self._handlers.get(msg_id)
        if handler is not None:
            return handler(link, msg, now_us)
        if msg_id in _PARAM_MESSAGES:
            broadcast = msg_id == mavlink.MAVLINK_MSG_ID_PARAM_SET  # PX4 announces every change on all links
            return [(None if broadcast else link, reply) for reply in self._params.on_message(msg)]
        if msg_id in _MISSION_MESSAGES:
            return self._on_mission_message(link, msg, now_us)
        if msg_id in _OFFBOARD_MESSAGES and self._offboard is not None:
            return [(None, reply) for reply in self._offboard.on_message(msg, now_us)]  # STATUSTEXT: every link
        self.unhandled += 1
        return []

    def _on_command(self, link: int, msg: MAVLinkMessage, now_us: int) -> list[Outbound]:
        ack = self._commands.on_message(msg, link, now_us)
        out: list[Outbound] = list(self._telemetry.drain())  # a requested message goes out before its ACK
        return out if ack is None else [*out, (link, ack)]

    def _on_set_mode(self, link: int, msg: MAVLinkMessage, now_us: int) -> list[Outbound]:
        """SET_MODE (#11) has no ACK: the next HEARTBEAT shows the outcome."""
        if msg.target_system == self._system_id:
            main, sub = decode_custom_mode(msg.custom_mode)
            self._flight_commands.set_mode_bits(msg.base_mode, main, sub, now_us)
        return []

    def _on_heartbeat(self, link: int, msg: MAVLinkMessage, now_us: int) -> list[Outbound]:
        if self._senders.feeds_link_timer(msg):
            self._commander.on_gcs_heartbeat(msg.get_srcSystem(), now_us)
        return []

    def _on_ping(self, link: int, msg: MAVLinkMessage, now_us: int) -> list[Outbound]:
        if msg.target_system != 0:
            return []
        reply = mavlink.MAVLink_ping_message(msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent())
        return [(link, reply)]

    def _on_timesync(self, link: int, msg: MAVLinkMessage, now_us: int) -> list[Outbound]:
        """tc1 = 0 is a request: PX4 answers tc1 = its time in ns, ts1 echoed; tc1 != 0 answers a request of ours."""
        if msg.tc1 != 0:
            return []
        reply = mavlink.MAVLink_timesync_message(now_us * 1000, msg.ts1)
        return [(link, reply)]

    def _on_ftp(self, link: int, msg: MAVLinkMessage, now_us: int) -> list[Outbound]:
        reply = ftp_nak(msg, self._system_id)
        return [] if reply is None else [(link, reply)]

    def _on_mission_message(self, link: int, msg: MAVLinkMessage, now_us: int) -> list[Outbound]:
        if self._mission is not None:
            return [(link, reply) for reply in self._mission.on_message(msg, now_us)]
        return self._mission_refusal(link, msg, MavMissionResult.UNSUPPORTED)

    def _mission_refusal(self, link: int, msg: MAVLinkMessage, result: MavMissionResult) -> list[Outbound]:
        if msg.get_msgId() == mavlink.MAVLINK_MSG_ID_MISSION_ACK or msg.target_system != self._system_id:
            return []
        mission_type = getattr(msg, "mission_type", MavMissionType.MISSION)
        return [(link, mavlink.MAVLink_mission_ack_message(
            msg.get_srcSystem(), msg.get_srcComponent(), result, mission_type))]
