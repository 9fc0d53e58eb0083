"""MissionUploader and MissionDownloader: the GCS side of the mission protocol, pure and clock-free.

Each takes inbound messages with `on_message(msg, now_us)` and is driven by `tick(now_us)`;
both return the messages to send. The first `tick` starts the transfer. Timing follows MAVSDK's
mission transfer client: every step waits `timeout_us` (0.5 s) and is retried up to `retries`
(5) times before the transfer fails. When `done`, `succeeded` tells the outcome, `error` says
what went wrong in one line, and `result` is the MAV_MISSION_RESULT the vehicle sent (if any).

Upload: MISSION_COUNT (re-sent until the first request) -> answer each MISSION_REQUEST_INT (or
legacy MISSION_REQUEST) with its MISSION_ITEM_INT -> MISSION_ACK. While items flow the vehicle
re-requests on its own, so the uploader answers every request but counts only a new seq as
progress, and re-sends the last item when the final ACK is late (the vehicle answers a repeated
last item with the ACK again). An ACCEPTED ACK before the last
item was requested is a protocol error. Download: MISSION_REQUEST_LIST -> MISSION_COUNT ->
MISSION_REQUEST_INT for each seq in turn (re-requested on timeout) -> MISSION_ACK; items with an
unexpected seq are ignored, so the result has no duplicates.
"""

from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import MissionItem

TIMEOUT_US = 500_000
RETRIES = 5
MISSION_ACCEPTED = 0
INVALID_SEQUENCE = 13
OPERATION_CANCELLED = 15


def result_name(result: int) -> str:
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT {result}"


@dataclass(frozen=True, slots=True)
class Target:
    """Who the transfer talks to (the vehicle) and, when known, who we are (to ignore others' replies)."""

    sysid: int
    compid: int = 1
    own_sysid: int | None = None
    own_compid: int | None = None

    def is_reply(self, msg) -> bool:
        """msg comes from the vehicle and is addressed to us (or to everyone)."""
        if msg.get_srcSystem() != self.sysid or msg.get_srcComponent() != self.compid:
            return False
        own = (self.own_sysid, self.own_compid)
        return own == (None, None) or (msg.target_system in (0, own[0]) and msg.target_component in (0, own[1]))


class _Transfer:
    """What uploads and downloads share: targeting, the step timer with retries, and the outcome."""

    def __init__(self, target: Target, mission_type: int, timeout_us: int, retries: int) -> None:
        self.target, self.mission_type = target, mission_type
        self._timeout_us, self._retries = timeout_us, retries
        self._started = False
        self._step_us = 0
        self._tries = 0
        self.done = False
        self.succeeded = False
        self.error: str | None = None
        self.result: int | None = None

    HANDLED: frozenset[str] = frozenset()

    def _accepts(self, msg) -> bool:
        """Only the mission messages this transfer expects, from the target, for our mission type."""
        if self.done or not self._started or msg.get_type() not in self.HANDLED:
            return False
        return self.target.is_reply(msg) and msg.mission_type == self.mission_type

    def _step(self, now_us: int) -> None:
        """The transfer made progress now: the step timer and its retry count start again."""
        self._step_us, self._tries = now_us, 0

    def _timed_out(self, now_us: int) -> bool:
        """True when the current step is overdue; counts a retry, and fails the transfer after the last."""
        if now_us - self._step_us < self._timeout_us:
            return False
        self._tries += 1
        self._step_us = now_us
        if self._tries > self._retries:
            self._fail(f"no answer from the vehicle after {self._retries} retries")
            return False
        return True

    def _fail(self, error: str, result: int | None = None) -> None:
        self.done, self.succeeded, self.error, self.result = True, False, error, result

    def _succeed(self) -> None:
        self.done, self.succeeded, self.result = True, True, MISSION_ACCEPTED

    def _ack(self, result: int):
        return mavlink.MAVLink_mission_ack_message(self.target.sysid, self.target.compid, result, self.mission_type)

    def _ack_failure(self, msg) -> None:
        self._fail(f"the vehicle refused the transfer: {result_name(msg.type)}", msg.type)

    def tick(self, now_us: int) -> list:
        """Start the transfer on the first call; afterwards re-send what the current step is waiting on."""
        if self.done:
            return []
        if not self._started:
            self._started = True
            self._step(now_us)
            return [self._opening()]
        if self._timed_out(now_us):
            return self._retry()
        return [self._ack(OPERATION_CANCELLED)] if self.done and self._vehicle_busy() else []  # gave up: free the vehicle

    def cancel(self, now_us: int) -> list:
        """Abandon the transfer; the vehicle is told with MISSION_ACK(OPERATION_CANCELLED). A finished one stays as it was."""
        if self.done:
            return []
        if not self._started:
            self._fail("cancelled")
            return []
        self._fail("cancelled", OPERATION_CANCELLED)
        return [self._ack(OPERATION_CANCELLED)]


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

    def _opening(self):
        return self._count()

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
            if msg.type != MISSION_ACCEPTED:
                self._ack_failure(msg)
            elif self._sent_up_to == len(self._items) - 1:
                self._succeed()
            else:
                self._fail(f"the vehicle accepted after only {self._sent_up_to + 1} of {len(self._items)} items")
        return []

    def _on_request(self, seq: int, now_us: int) -> list:
        """Answer every request for the next item or one already sent; only a new seq counts as progress."""
        if not 0 <= seq < len(self._items) or seq > self._sent_up_to + 1:
            self._fail(f"the vehicle requested item {seq}, which is not next of {len(self._items)}", INVALID_SEQUENCE)
            return [self._ack(INVALID_SEQUENCE)]
        if seq > self._sent_up_to:
            self._sent_up_to = seq
            self._step(now_us)
        return [self._item(seq)]

    def _count(self):
        return mavlink.MAVLink_mission_count_message(self.target.sysid, self.target.compid, len(self._items), self.mission_type)

    def _item(self, seq: int):
        it = self._items[seq]
        return mavlink.MAVLink_mission_item_int_message(
            self.target.sysid, self.target.compid, it.seq, it.frame, it.command, it.current, it.autocontinue,
            it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, self.mission_type,
        )


class MissionDownloader(_Transfer):
    """Downloads the target vehicle's mission; `items` holds it once `succeeded`."""

    HANDLED = frozenset({"MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ACK"})

    def __init__(self, target: Target, mission_type: int = 0, timeout_us: int = TIMEOUT_US, retries: int = RETRIES) -> None:
        super().__init__(target, mission_type, timeout_us, retries)
        self._count: int | None = None
        self._received: list[MissionItem] = []

    @property
    def items(self) -> list[MissionItem]:
        return list(self._received) if self.succeeded else []

    def _opening(self):
        return self._request_list()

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
                return [self._ack(MISSION_ACCEPTED)]
            return [self._request(0)]
        if kind == "MISSION_ITEM_INT" and self._count is not None and msg.seq == len(self._received):
            self._received.append(_item_of(msg))
            self._step(now_us)
            if len(self._received) < self._count:
                return [self._request(len(self._received))]
            self._succeed()
            return [self._ack(MISSION_ACCEPTED)]
        if kind == "MISSION_ACK" and msg.type != MISSION_ACCEPTED:
            self._ack_failure(msg)
        return []

    def _request_list(self):
        return mavlink.MAVLink_mission_request_list_message(self.target.sysid, self.target.compid, self.mission_type)

    def _request(self, seq: int):
        return mavlink.MAVLink_mission_request_int_message(self.target.sysid, self.target.compid, seq, self.mission_type)


def _item_of(msg) -> MissionItem:
    return MissionItem(
        seq=msg.seq, frame=msg.frame, command=msg.command, current=msg.current, autocontinue=msg.autocontinue,
        param1=msg.param1, param2=msg.param2, param3=msg.param3, param4=msg.param4,
        x=msg.x, y=msg.y, z=msg.z, mission_type=msg.mission_type,
    )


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
