"""MissionUploader and MissionDownloader: the GCS side of the mission protocol, pure and clock-free.

Each is an Exchange (gcs/link/exchange.py): it takes inbound messages with `on_message(msg, now_us)`
and is driven by `tick(now_us)`; both return the messages to send. The first `tick` starts the
transfer. Timing follows MAVSDK's mission transfer client: every step waits `timeout_us` (0.5 s)
and is retried up to `retries` (5) times before the transfer fails. When `done`, `succeeded`
tells the outcome, `error` says what went wrong in one line, and `result` is the
MAV_MISSION_RESULT the vehicle sent (if any).

Upload: MISSION_COUNT (re-sent until the first request) -> answer each MISSION_REQUEST_INT (or
legacy MISSION_REQUEST) with its MISSION_ITEM_INT -> MISSION_ACK. While items flow the vehicle
re-requests on its own, so the uploader answers every request but counts only a new seq as
progress, and re-sends the last item when the final ACK is late (the vehicle answers a repeated
last item with the ACK again). An ACCEPTED ACK before the last item was requested is a protocol
error. Download: MISSION_REQUEST_LIST -> MISSION_COUNT ->
MISSION_REQUEST_INT for each seq in turn (re-requested on timeout) -> MISSION_ACK; items with an
unexpected seq are ignored, so the result has no duplicates.
"""


from gcs.link.exchange import Exchange, Message, Target
from sim.mavlink import MavMissionResult, MissionItem, mavlink

TIMEOUT_US = 500_000
RETRIES = 5
VEHICLE_TRANSFER_TIMEOUT_US = 5_000_000
"""PX4 abandons a transfer after 5 s without a word from its partner (its mission protocol timeout)."""
RETRIES_WHILE_THE_VEHICLE_WAITS = VEHICLE_TRANSFER_TIMEOUT_US // TIMEOUT_US - 1
"""Retries that keep a step asking for as long as the vehicle keeps the transfer open: 10 tries in all.
Over LP(20, 25) a request or its answer is lost 36 % of the time, so MAVSDK's 6 tries lose 0.2 % of the
steps (about one 92-item download in 5 fails) and 10 tries lose 0.004 % (about one in 300)."""

__all__ = ["RETRIES_WHILE_THE_VEHICLE_WAITS", "MissionDownloader", "MissionUploader", "Target", "result_name"]


def result_name(result: int) -> str:
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT {result}"


class _Transfer(Exchange):
    """What uploads and downloads share: the mission type, the MAV_MISSION_RESULT, the ACKs, cancelling."""

    HANDLED: frozenset[str] = frozenset()

    def __init__(self, target: Target, mission_type: int, timeout_us: int, retries: int) -> None:
        super().__init__(target, timeout_us, retries)
        self.mission_type = mission_type
        self.result: int | None = None

    @property
    def answered(self) -> bool:
        """The transfer ended with the vehicle's verdict (a MISSION_ACK), not in silence."""
        return self.result is not None

    def _accepts(self, msg: Message) -> bool:
        """Only the mission messages this transfer expects, from the target, for our mission type."""
        if self.done or not self._started or msg.get_type() not in self.HANDLED:
            return False
        return self.target.is_reply(msg) and msg.mission_type == self.mission_type

    def _step(self, now_us: int) -> None:
        """The transfer made progress now: the step timer and its retry count start again."""
        self._timer.progress(now_us)

    def _vehicle_busy(self) -> bool:
        raise NotImplementedError

    def _fail(self, error: str, result: int | None = None) -> None:
        super()._fail(error)
        self.result = result

    def _succeed(self) -> None:
        super()._succeed()
        self.result = MavMissionResult.ACCEPTED

    def _ack(self, result: int) -> Message:
        return mavlink.MAVLink_mission_ack_message(self.target.sysid, self.target.compid, result, self.mission_type)

    def _ack_failure(self, msg: Message) -> None:
        self._fail(f"the vehicle refused the transfer: {result_name(msg.type)}", msg.type)

    def _after_giving_up(self) -> list[Message]:
        return [self._ack(MavMissionResult.OPERATION_CANCELLED)] if self._vehicle_busy() else []  # free the vehicle

    def cancel(self, now_us: int) -> list[Message]:
        """Abandon the transfer; the vehicle is told with MISSION_ACK(OPERATION_CANCELLED).

        A finished one stays as it was."""
        if self.done:
            return []
        if not self._started:
            self._fail("cancelled")
            return []
        self._fail("cancelled", MavMissionResult.OPERATION_CANCELLED)
        return [self._ack(MavMissionResult.OPERATION_CANCELLED)]


class MissionUploader(_Transfer):
    """Uploads `items` (seq 0..N-1, one mission_type) to the target vehicle."""

    HANDLED = frozenset({"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"})

    def __init__(self, items: list[MissionItem], target: Target, mission_type: int = 0,
                 timeout_us: int = TIMEOUT_US, retries: int = RETRIES) -> None:
        super().__init__(target, mission_type, timeout_us, retries)
        self._items = list(items)
        self._sent_up_to = -1  # highest seq sent
        problem = _plan_problem(self._items, mission_type)
        if problem is not None:
            self._fail(problem)

    def _opening(self) -> list[Message]:
        return [self._count()]

    def _retry(self) -> list:
        if self._sent_up_to < 0:
            return [self._count()]
        if self._sent_up_to == len(self._items) - 1:
            return [self._item(self._sent_up_to)]  # the final ACK is late: the vehicle re-ACKs a repeated last item
        return []

    def _vehicle_busy(self) -> bool:
        return self._sent_up_to >= 0

    def on_message(self, msg, now_us: int) -> list:
        if not self._accepts(msg):
            return []
        kind = msg.get_type()
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            return self._on_request(msg.seq, now_us)
        if kind == "MISSION_ACK":
            if msg.type != MavMissionResult.ACCEPTED:
                self._ack_failure(msg)
            elif self._sent_up_to == len(self._items) - 1:
                self._succeed()
            else:
                self._fail(f"the vehicle accepted after only {self._sent_up_to + 1} of {len(self._items)} items")
        return []

    def _on_request(self, seq: int, now_us: int) -> list:
        """Answer every request for the next item or one already sent; only a new seq counts as progress."""
        if not 0 <= seq < len(self._items) or seq > self._sent_up_to + 1:
            self._fail(
                f"the vehicle requested item {seq}, which is not next of {len(self._items)}",
                MavMissionResult.INVALID_SEQUENCE,
            )
            return [self._ack(MavMissionResult.INVALID_SEQUENCE)]
        if seq > self._sent_up_to:
            self._sent_up_to = seq
            self._step(now_us)
        return [self._item(seq)]

    def _count(self):
        return mavlink.MAVLink_mission_count_message(self.target.sysid, self.target.compid, len(self._items),
                                                     self.mission_type)

    def _item(self, seq: int):
        it = self._items[seq]
        return mavlink.MAVLink_mission_item_int_message(
            self.target.sysid, self.target.compid, it.seq, it.frame, it.command, it.current, it.autocontinue,
            it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, self.mission_type,
        )


class MissionDownloader(_Transfer):
    """Downloads the target vehicle's mission; `items` holds it once `succeeded`."""

    HANDLED = frozenset({"MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ACK"})

    def __init__(self, target: Target, mission_type: int = 0, timeout_us: int = TIMEOUT_US,
                 retries: int = RETRIES) -> None:
        super().__init__(target, mission_type, timeout_us, retries)
        self._count: int | None = None
        self._received: list[MissionItem] = []

    @property
    def items(self) -> list[MissionItem]:
        return list(self._received) if self.succeeded else []

    def _opening(self) -> list[Message]:
        return [self._request_list()]

    def _retry(self) -> list:
        return [self._request_list() if self._count is None else self._request(len(self._received))]

    def _vehicle_busy(self) -> bool:
        return True

    def on_message(self, msg, now_us: int) -> list:
        if not self._accepts(msg):
            return []
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and self._count is None:
            self._count = msg.count
            self._step(now_us)
            if msg.count == 0:
                self._succeed()
                return [self._ack(MavMissionResult.ACCEPTED)]
            return [self._request(0)]
        if kind == "MISSION_ITEM_INT" and self._count is not None and msg.seq == len(self._received):
            self._received.append(MissionItem.from_message(msg))
            self._step(now_us)
            if len(self._received) < self._count:
                return [self._request(len(self._received))]
            self._succeed()
            return [self._ack(MavMissionResult.ACCEPTED)]
        if kind == "MISSION_ACK" and msg.type != MavMissionResult.ACCEPTED:
            self._ack_failure(msg)
        return []

    def _request_list(self):
        return mavlink.MAVLink_mission_request_list_message(self.target.sysid, self.target.compid, self.mission_type)

    def _request(self, seq: int):
        return mavlink.MAVLink_mission_request_int_message(self.target.sysid, self.target.compid, seq,
                                                           self.mission_type)


def _plan_problem(items: list[MissionItem], mission_type: int) -> str | None:
    """Why the items cannot be uploaded as they are (MAVSDK's checks), or None."""
    if not items:
        return "no mission items to upload (clear the mission instead)"
    for index, item in enumerate(items):
        if item.seq != index:
            return f"item {index} has seq {item.seq}: items must be numbered 0..{len(items) - 1}"
        if item.mission_type != mission_type:
            return f"item {index} has mission_type {item.mission_type}, the transfer is for {mission_type}"
    if sum(1 for item in items if item.current) != 1:
        return "exactly one item must be marked current (usually item 0)"
    return None
