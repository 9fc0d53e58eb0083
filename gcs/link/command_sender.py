"""CommandSender: one MAVLink command until its COMMAND_ACK, as MAVSDK's command sender does it (pure).

COMMAND_LONG is re-sent with the confirmation field counting up (the vehicle can tell a
retransmission from a new command); COMMAND_INT carries global positions exactly (degrees * 1e7
integers) and has no confirmation. An ACK with MAV_RESULT_IN_PROGRESS stops the retries and waits
`IN_PROGRESS_TIMEOUT_US` for the final one. Any result but ACCEPTED fails the command, with the
STATUSTEXTs the vehicle sent while it was pending as the reason (PX4 explains a refusal that way).
"""

import math
from collections.abc import Callable

from gcs.link.exchange import Exchange, Message, Target
from sim.mavlink import MavResult, mavlink

TIMEOUT_US = 500_000
RETRIES = 3  # four sends in all
IN_PROGRESS_TIMEOUT_US = 3_000_000
PARAM_COUNT = 7
_UNSET = math.nan


def result_name(result: int) -> str:
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_RESULT {result}"


class CommandSender(Exchange):
    """One command to the target; `what` names it in errors ("arming", "take-off")."""

    def __init__(self, target: Target, command: int, build: Callable[[int], Message], what: str,
                 timeout_us: int = TIMEOUT_US, retries: int = RETRIES) -> None:
        super().__init__(target, timeout_us, retries)
        self.command = command
        self.what = what
        self._build = build
        self._sends = 0
        self.result: int | None = None
        self.vehicle_said: list[str] = []

    @property
    def answered(self) -> bool:
        """A COMMAND_ACK came, whatever its result."""
        return self.result is not None

    def _opening(self) -> list[Message]:
        return self._send()

    def _retry(self) -> list[Message]:
        return self._send()

    def _send(self) -> list[Message]:
        message = self._build(self._sends)
        self._sends += 1
        return [message]

    def _silence(self) -> str:
        return f"{self.what}: no COMMAND_ACK after {self._sends} tries"

    def on_message(self, msg: Message, now_us: int) -> list[Message]:
        if self.done or not self._started or not self.target.is_reply(msg):
            return []
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            text = msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace")
            self.vehicle_said.append(text.rstrip("\x00"))
        elif kind == "COMMAND_ACK" and msg.command == self.command:
            self._on_ack(int(msg.result), now_us)
        return []

    def _on_ack(self, result: int, now_us: int) -> None:
        self.result = result
        if result == MavResult.IN_PROGRESS:
            self._timer.progress(now_us, IN_PROGRESS_TIMEOUT_US)
        elif result == MavResult.ACCEPTED:
            self._succeed()
        else:
            reason = "; ".join(self.vehicle_said)
            self._fail(f"{self.what} refused ({result_name(result)}){': ' + reason if reason else ''}")


def command_long(target: Target, command: int, *params: float, what: str, **timing: int) -> CommandSender:
    """COMMAND_LONG with up to seven parameters (the rest unset, NaN, as MAVSDK sends them)."""
    padded = (tuple(float(p) for p in params) + (_UNSET,) * PARAM_COUNT)[:PARAM_COUNT]

    def build(confirmation: int) -> Message:
        return mavlink.MAVLink_command_long_message(target.sysid, target.compid, command, min(confirmation, 255),
                                                    *padded)

    return CommandSender(target, command, build, what, **timing)


def command_int(target: Target, command: int, frame: int, params: tuple[float, float, float, float], lat_deg: float,
                lon_deg: float, alt_m: float, what: str, **timing: int) -> CommandSender:
    """COMMAND_INT for a global position: latitude and longitude travel as degrees * 1e7 integers, which a
    float COMMAND_LONG parameter (7 digits, about 0.5 m) cannot carry precisely."""

    def build(_: int) -> Message:
        return mavlink.MAVLink_command_int_message(target.sysid, target.compid, frame, command, 0, 0, *params,
                                                   round(lat_deg * 1e7), round(lon_deg * 1e7), alt_m)

    return CommandSender(target, command, build, what, **timing)
