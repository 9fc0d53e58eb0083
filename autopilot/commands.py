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

from autopilot.types import Decision
from sim.mavlink import MavCmd, MavResult, mavlink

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


@dataclass(slots=True)
class _Executed:
    key: tuple
    decision: Decision
    time_us: int
    state_after: Hashable
    confirmation: int


class CommandDispatcher:
    """Routes each command to its handler and answers with one COMMAND_ACK.

    `state_token()` returns something that changes whenever the vehicle's arming state or mode
    changes; `retransmit_window_us` is how long (simulated time) a duplicate is recognised.
    Commands in `always_run` (requests for messages) are not treated as duplicates when repeated
    as new commands (confirmation 0): a client asks again because the answer was lost, so the
    answer must go out again. A COMMAND_LONG whose confirmation is above 0 declares itself a
    retransmission, so one matching the previous command is only re-ACKed, whatever its kind; so is
    the original arriving after its retransmission (a link that reorders).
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

    def on_message(self, msg: mavlink.MAVLink_message, link: int,
                   now_us: int) -> mavlink.MAVLink_command_ack_message | None:
        """Handle a COMMAND_LONG or COMMAND_INT; returns its ACK (None when it is not for us)."""
        if not self.is_for_me(msg):
            return None
        command = command_from_message(msg, link)
        sender = (command.source_system, command.source_component)
        key = (command.command, _nan_safe(command.params), command.frame, link)
        previous = self._last_by_sender.get(sender)
        confirmation = getattr(msg, "confirmation", 0)  # COMMAND_INT has no confirmation field
        if (
            previous is not None
            and previous.key == key
            and now_us - previous.time_us <= self._window_us
            and (confirmation > 0 or previous.confirmation > 0 or (
                command.command not in self._always_run and previous.state_after == self._state_token()))
        ):
            self.duplicates += 1
            return self._ack(command, previous.decision)
        decision = self._run(command, now_us)
        if decision.accepted:
            self._last_by_sender[sender] = _Executed(key, decision, now_us, self._state_token(), confirmation)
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
