"""Telemetry for every link: due streams, SET/GET_MESSAGE_INTERVAL and REQUEST_MESSAGE, as PX4 answers them (pure).

Messages are built from a VehicleSnapshot taken at most once per call, and only when some
stream is due or a message was requested. Replies are queued per link in `outbox`.
"""

import math
from collections.abc import Callable, Mapping

from autopilot.commands import Command
from autopilot.telemetry.messages import BUILDERS, Builder, VehicleSnapshot
from autopilot.telemetry.streams import StreamSchedule
from autopilot.types import ACCEPT, Decision
from sim.mavlink import MavCmd, MavResult, mavlink

# Legacy request commands PX4 maps onto REQUEST_MESSAGE.
_LEGACY_REQUESTS: dict[int, int] = {
    MavCmd.REQUEST_AUTOPILOT_CAPABILITIES: mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
    MavCmd.GET_HOME_POSITION: mavlink.MAVLINK_MSG_ID_HOME_POSITION,
}
_REQUEST_ONLY = (mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,)
STREAMABLE_IDS = frozenset(BUILDERS) - frozenset(_REQUEST_ONLY)
"""Messages SET_MESSAGE_INTERVAL may stream; AUTOPILOT_VERSION is sent on request only."""


class TelemetryService:
    """Stream schedules per link plus the builders; `outbox` holds (link index, message) pairs."""

    def __init__(self, link_rates_hz: list[Mapping[int, float]], snapshot: Callable[[], VehicleSnapshot],
                 start_us: int = 0) -> None:
        self._builders: dict[int, Builder] = dict(BUILDERS)
        self._schedules = [StreamSchedule(rates, STREAMABLE_IDS, start_us) for rates in link_rates_hz]
        self._snapshot = snapshot
        self.outbox: list[tuple[int, mavlink.MAVLink_message]] = []

    def use_builder(self, msg_id: int, builder: Builder) -> None:
        """A component that owns a message builds it from now on (the mission component's MISSION_CURRENT)."""
        self._builders[msg_id] = builder

    def schedule(self, link: int) -> StreamSchedule:
        return self._schedules[link]

    def update(self, now_us: int) -> None:
        """Queue every stream message that is due on any link. A message due on several links at once is
        built once (from the same snapshot it would carry the same fields) and packed on each."""
        snap: VehicleSnapshot | None = None
        built: dict[int, mavlink.MAVLink_message | None] = {}
        for link, schedule in enumerate(self._schedules):
            for msg_id in schedule.due(now_us):
                if msg_id in built:
                    msg = built[msg_id]
                else:
                    snap = snap or self._snapshot()
                    msg = built[msg_id] = self._builders[msg_id](snap)
                if msg is not None:
                    self.outbox.append((link, msg))

    def send_now(self, msg_id: int, link: int | None = None) -> None:
        """Queue one message at once (e.g. HOME_POSITION after the home moved), on one or all links."""
        msg = self._builders[msg_id](self._snapshot())
        if msg is None:
            return
        for target in range(len(self._schedules)) if link is None else (link,):
            self.outbox.append((target, msg))

    # ----- command handlers: (Command, now_us) -> Decision ---------------------------------

    def set_message_interval(self, cmd: Command, now_us: int) -> Decision:
        """MAV_CMD_SET_MESSAGE_INTERVAL: p1 message id, p2 interval us (-1 stop, 0 default)."""
        msg_id, interval = cmd.param(1), cmd.param(2)
        if not (math.isfinite(msg_id) and math.isfinite(interval)):
            return Decision(MavResult.FAILED, "SET_MESSAGE_INTERVAL: p1 (message id) and p2 (interval) must be set")
        if any(cmd.param(i, 0.0) != 0.0 for i in (3, 4, 7)):
            return Decision(MavResult.FAILED,
                            "SET_MESSAGE_INTERVAL: p3, p4 and the response target p7 must be unset or 0")
        if int(msg_id) == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            return Decision(MavResult.FAILED, "the HEARTBEAT rate is fixed at 1 Hz")
        if not self._schedules[cmd.link].set_interval(int(msg_id), int(interval), now_us):
            return Decision(MavResult.FAILED, f"no stream for message id {int(msg_id)}")
        return ACCEPT

    def get_message_interval(self, cmd: Command, now_us: int) -> Decision:
        """MAV_CMD_GET_MESSAGE_INTERVAL: answered with MESSAGE_INTERVAL (-1 stopped, 0 not available)."""
        return self._answer_interval(cmd.link, cmd.param(1))

    def _answer_interval(self, link: int, msg_id: float) -> Decision:
        # MESSAGE_INTERVAL's message_id is a uint16, so larger ids (MAVLink 2 allows 2^24) cannot be answered.
        if not math.isfinite(msg_id) or not 0 <= msg_id < 2**16:
            return Decision(MavResult.DENIED,
                            "the message id must be a number in [0, 65535]: MESSAGE_INTERVAL carries no larger one")
        interval = self._schedules[link].interval_us(int(msg_id))
        self.outbox.append((link, mavlink.MAVLink_message_interval_message(int(msg_id), interval)))
        return ACCEPT

    def request_message(self, cmd: Command, now_us: int) -> Decision:
        """MAV_CMD_REQUEST_MESSAGE and its legacy forms: send once; MavResult.DENIED when we cannot build it."""
        msg_id = _LEGACY_REQUESTS.get(cmd.command)
        if msg_id is None:
            requested = cmd.param(1)
            msg_id = int(requested) if math.isfinite(requested) and requested >= 0 else -1
        if msg_id == mavlink.MAVLINK_MSG_ID_MESSAGE_INTERVAL:
            return self._answer_interval(cmd.link, cmd.param(2))
        builder = self._builders.get(msg_id)
        if builder is None:
            return Decision(MavResult.DENIED, f"message {msg_id} cannot be requested")
        msg = builder(self._snapshot())
        if msg is None:
            return Decision(MavResult.DENIED, f"message {msg_id} has nothing to report now")
        self.outbox.append((cmd.link, msg))
        return ACCEPT

    def drain(self) -> list[tuple[int, mavlink.MAVLink_message]]:
        out, self.outbox = self.outbox, []
        return out
