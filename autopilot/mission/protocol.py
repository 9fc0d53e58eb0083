"""MissionServer: the vehicle side of the MAVLink mission protocol, as a clock-free state machine.

Upload is MISSION_COUNT -> MISSION_REQUEST_INT(seq) -> MISSION_ITEM_INT(seq) ... -> MISSION_ACK;
download is MISSION_REQUEST_LIST -> MISSION_COUNT -> (MISSION_REQUEST_INT -> MISSION_ITEM_INT)* ->
MISSION_ACK; the download ends when the last item is sent (MAVProxy sends no final ACK), and
requests outside a transfer are answered from the stored mission. The legacy MISSION_ITEM /
MISSION_REQUEST are served in kind. Rules follow PX4's mavlink_mission.cpp and the MAVLink
mission service:

- an upload replaces the stored mission only once every item arrived and passed validation;
  an error, a cancel or 5 s of silence leaves the stored mission as it was;
- the expected item is re-requested every 250 ms; an out-of-sequence item is dropped (and does
  not count as the peer being alive, so a flood of wrong items still times out);
- the item that ended an upload, sent again (its ACK was lost), gets the same ACK again: the last
  item ACCEPTED, a refused one its refusal. Any other item of the upload that just ended (accepted,
  refused or cancelled by its sender) arriving late is ignored, not answered ERROR as an item
  outside a transfer is: over a link that delays and reorders, a retransmitted item can arrive
  after the last one or after the cancel, and an ERROR then reaches the ground station as the
  answer to its next transfer, or in place of a lost ACCEPTED. After the 5 s timeout an item is
  an ERROR again (PX4's "no transfer"): a sender silent that long has no retransmission in flight;
- while one peer transfers, any other peer's COUNT, REQUEST_LIST, items or CLEAR_ALL get DENIED;
  the same peer sending MISSION_COUNT again restarts its upload (ArduPilot's policy: a client
  that gave up and retried is served at once);
- fence and rally (mission types FENCE and RALLY) go through the same transfers into their own
  stores (`fence.py`), each item checked on arrival; a refused item is also a STATUSTEXT, as PX4
  explains it ("Fence: too few vertices"). CLEAR_ALL with MAV_MISSION_TYPE_ALL clears all three;
- a whole mission is checked once its last item arrived (`feasibility`, PX4's mission feasibility
  check: every item inside the geofence): a refusal is MAV_MISSION_ERROR and a CRITICAL STATUSTEXT
  naming the item and the limit, and the stored mission stays as it was.
"""

from collections.abc import Callable
from dataclasses import dataclass, field

from autopilot.telemetry.messages import statustext
from sim.mavlink import MavComponent, MavMissionResult, MavMissionType, MavResult, MavSeverity, MissionItem, mavlink

from .fence import (
    FENCE_CAPACITY,
    RALLY_CAPACITY,
    FenceStore,
    PlanError,
    RallyStore,
    fence_item_problem,
    rally_item_problem,
)
from .store import MISSION_CAPACITY, MissionStore

RETRY_US = 250_000
TIMEOUT_US = 5_000_000


@dataclass(frozen=True, slots=True)
class Peer:
    """The (sysid, compid) a transfer belongs to."""

    sysid: int
    compid: int


@dataclass(slots=True)
class _Upload:
    peer: Peer
    mission_type: int
    count: int
    requested_us: int
    heard_us: int
    legacy: bool = False
    items: list[MissionItem] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class _Ended:
    """The last upload that ended: its late items are retransmissions, not a new transfer."""

    peer: Peer
    mission_type: int
    count: int
    final_seq: int | None
    """The item whose arrival ended it (None: its sender cancelled), answered `result` again."""
    result: int


@dataclass(slots=True)
class _Download:
    peer: Peer
    mission_type: int
    items: tuple[MissionItem, ...]
    heard_us: int


class MissionServer:
    """Answers mission-protocol messages addressed to (sysid, compid); writes accepted missions to `store`,
    fences to `fence` and rally points to `rally`.

    `validator(item) -> MAV_MISSION_RESULT` judges each mission item as it arrives. Times are simulated
    microseconds; call `tick` every loop for re-requests and timeouts. `ignored` counts messages
    dropped as not for us, out of sequence or unexpected. `feasibility(items)` (None: none) says why a
    complete mission upload is refused, or None.
    """

    def __init__(
        self, store: MissionStore, validator: Callable[[MissionItem], int], sysid: int, compid: int,
        capacity: int = MISSION_CAPACITY, retry_us: int = RETRY_US, timeout_us: int = TIMEOUT_US,
        fence: FenceStore | None = None, rally: RallyStore | None = None,
    ) -> None:
        self._store, self._validate = store, validator
        self.fence = fence if fence is not None else FenceStore()
        self.rally = rally if rally is not None else RallyStore()
        self._sysid, self._compid = sysid, compid
        self._capacities = {MavMissionType.MISSION: capacity, MavMissionType.FENCE: FENCE_CAPACITY,
                            MavMissionType.RALLY: RALLY_CAPACITY}
        self._retry_us, self._timeout_us = retry_us, timeout_us
        self._upload: _Upload | None = None
        self._download: _Download | None = None
        self._ended: _Ended | None = None
        self.ignored = 0
        self.feasibility: Callable[[tuple[MissionItem, ...]], str | None] | None = None
        self._handlers = {
            "MISSION_COUNT": self._on_count,
            "MISSION_ITEM_INT": self._on_item,
            "MISSION_ITEM": self._on_item,
            "MISSION_REQUEST_LIST": self._on_request_list,
            "MISSION_REQUEST_INT": self._on_request,
            "MISSION_REQUEST": self._on_request,
            "MISSION_ACK": self._on_ack,
            "MISSION_CLEAR_ALL": self._on_clear_all,
            "MISSION_SET_CURRENT": self._on_set_current,
        }

    @property
    def busy(self) -> bool:
        """True while an upload or download is in progress."""
        return self._upload is not None or self._download is not None

    def on_message(self, msg: mavlink.MAVLink_message, now_us: int) -> list[mavlink.MAVLink_message]:
        """Handle one inbound message; returns the replies. Messages for other targets are ignored."""
        handler = self._handlers.get(msg.get_type())
        if handler is None:
            return []
        ours = (self._compid, MavComponent.MISSIONPLANNER, 0)
        if msg.target_system != self._sysid or msg.target_component not in ours:
            self.ignored += 1
            return []
        return handler(msg, Peer(msg.get_srcSystem(), msg.get_srcComponent()), now_us)

    def tick(self, now_us: int) -> list[mavlink.MAVLink_message]:
        """Re-request the expected item, or give a transfer up after the protocol timeout."""
        up, down = self._upload, self._download
        if up is not None:
            if now_us - up.heard_us >= self._timeout_us:
                self._upload = None
                return [self._ack(up.peer, MavMissionResult.OPERATION_CANCELLED, up.mission_type),
                        _status("Mission upload timed out")]
            if now_us - up.requested_us >= self._retry_us:
                return [self._request(up, now_us)]
        if down is not None and now_us - down.heard_us >= self._timeout_us:
            self._download = None
            return [_status("Mission download timed out")]
        return []

    def set_current_command(self, param1: float) -> MavResult:
        """MAV_CMD_DO_SET_MISSION_CURRENT p1 (the seq; -1 or NaN keeps the current one); returns MAV_RESULT.

        Any set-current restarts the mission at that item, so p2 (reset) needs nothing more.
        """
        seq = self._store.current_seq if not param1 >= 0 else int(param1)
        return MavResult.ACCEPTED if self._store.set_current(seq) else MavResult.DENIED

    # -- the three stores ---------------------------------------------------------------------

    def _stored(self, mission_type: int) -> tuple[MissionItem, ...]:
        if mission_type == MavMissionType.FENCE:
            return self.fence.items
        if mission_type == MavMissionType.RALLY:
            return self.rally.items
        return self._store.mission.items

    def _replace(self, mission_type: int, items: tuple[MissionItem, ...]) -> None:
        """Store a whole accepted upload (PlanError: the fence's items do not fit together)."""
        if mission_type == MavMissionType.FENCE:
            self.fence.replace(items)
        elif mission_type == MavMissionType.RALLY:
            self.rally.replace(items)
        else:
            self._store.replace(items)

    def _item_problem(self, item: MissionItem) -> tuple[int, str | None] | None:
        """The MAV_MISSION_RESULT refusing one arriving item (with a STATUSTEXT for fence and rally), or None."""
        if item.mission_type == MavMissionType.FENCE:
            return fence_item_problem(item)
        if item.mission_type == MavMissionType.RALLY:
            return rally_item_problem(item)
        result = self._validate(item)
        return None if result == MavMissionResult.ACCEPTED else (result, None)

    # -- upload -------------------------------------------------------------------------------

    def _on_count(self, msg, peer: Peer, now_us: int) -> list:
        kind = msg.mission_type
        if kind not in self._capacities:
            return [self._ack(peer, MavMissionResult.UNSUPPORTED, kind)]
        if self._other_peer_busy(peer):
            return [self._ack(peer, MavMissionResult.DENIED, kind)]
        self._upload = self._download = None
        self._ended = None
        if msg.count > self._capacities[kind]:
            return [self._ack(peer, MavMissionResult.NO_SPACE, kind)]
        if msg.count == 0:
            self._replace(kind, ())
            return [self._ack(peer, MavMissionResult.ACCEPTED, kind)]
        self._upload = _Upload(peer, kind, msg.count, now_us, now_us)
        return [self._request(self._upload, now_us)]

    def _on_item(self, msg, peer: Peer, now_us: int) -> list:
        up = self._upload
        if up is None:
            return self._late_item(msg, peer)
        if up.peer != peer:
            return [self._ack(peer, MavMissionResult.DENIED, msg.mission_type)]
        if msg.seq != len(up.items) or msg.mission_type != up.mission_type:
            self.ignored += 1
            return []
        legacy = msg.get_type() == "MISSION_ITEM"
        item: MissionItem | None
        problem: tuple[int, str | None] | None = None
        if legacy:
            item, result = MissionItem.from_legacy_message(msg)
            if item is None:
                problem = (result, None)
        else:
            item = MissionItem.from_message(msg)
        if item is not None and problem is None:
            problem = self._item_problem(item)
        if item is None or problem is not None:
            problem = problem or (MavMissionResult.ERROR, None)
            self._end(up, msg.seq, problem[0])
            return self._refusal(up, problem)
        up.items.append(item)
        up.legacy, up.heard_us = legacy, now_us
        if len(up.items) < up.count:
            return [self._request(up, now_us)]
        infeasible = self.feasibility(tuple(up.items)) \
            if up.mission_type == MavMissionType.MISSION and self.feasibility is not None else None
        if infeasible is not None:
            self._end(up, msg.seq, MavMissionResult.ERROR)
            return [self._ack(peer, MavMissionResult.ERROR, up.mission_type),
                    *statustext(MavSeverity.CRITICAL, f"Mission rejected: {infeasible}")]
        try:
            self._replace(up.mission_type, tuple(up.items))
        except PlanError as error:
            self._end(up, msg.seq, MavMissionResult.ERROR)
            return self._refusal(up, (MavMissionResult.ERROR, str(error)))
        self._end(up, msg.seq, MavMissionResult.ACCEPTED)
        return [self._ack(peer, MavMissionResult.ACCEPTED, up.mission_type)]

    def _late_item(self, msg, peer: Peer) -> list:
        """An item while no upload runs: the one that ended the last upload again (its ACK was lost) gets that
        ACK again; any other item of the upload that just ended is a retransmission overtaken by its end."""
        ended = self._ended
        if ended is None or (ended.peer, ended.mission_type) != (peer, msg.mission_type) or \
                not 0 <= msg.seq < ended.count:
            return [self._ack(peer, MavMissionResult.ERROR, msg.mission_type)]
        if msg.seq == ended.final_seq:
            return [self._ack(peer, ended.result, msg.mission_type)]
        self.ignored += 1
        return []

    def _end(self, up: _Upload, final_seq: int | None, result: int) -> None:
        self._upload = None
        self._ended = _Ended(up.peer, up.mission_type, up.count, final_seq, result)

    def _refusal(self, up: _Upload, problem: tuple[int, str | None]) -> list:
        result, reason = problem
        replies = [self._ack(up.peer, result, up.mission_type)]
        return replies + ([] if reason is None else [_status(reason)])

    def _request(self, up: _Upload, now_us: int):
        up.requested_us = now_us
        kind = mavlink.MAVLink_mission_request_message if up.legacy else mavlink.MAVLink_mission_request_int_message
        return kind(up.peer.sysid, up.peer.compid, len(up.items), up.mission_type)

    # -- download -----------------------------------------------------------------------------

    def _on_request_list(self, msg, peer: Peer, now_us: int) -> list:
        kind = msg.mission_type
        if kind not in self._capacities:
            return [self._ack(peer, MavMissionResult.UNSUPPORTED, kind)]
        if self._upload is not None or self._other_peer_busy(peer):
            return [self._ack(peer, MavMissionResult.DENIED, kind)]
        items = self._stored(kind)
        self._download = _Download(peer, kind, items, now_us) if items else None
        return [mavlink.MAVLink_mission_count_message(peer.sysid, peer.compid, len(items), kind)]

    def _on_request(self, msg, peer: Peer, now_us: int) -> list:
        kind = msg.mission_type
        if kind not in self._capacities:
            return [self._ack(peer, MavMissionResult.INVALID_SEQUENCE, kind)]
        if self._upload is not None or self._other_peer_busy(peer):
            return [self._ack(peer, MavMissionResult.DENIED, kind)]
        down = self._download
        items = down.items if down is not None and down.mission_type == kind else self._stored(kind)
        if not 0 <= msg.seq < len(items):
            self._download = None
            return [self._ack(peer, MavMissionResult.INVALID_SEQUENCE, kind)]
        if down is not None and down.mission_type == kind:
            down.heard_us = now_us
            if msg.seq == len(items) - 1:
                self._download = None  # done; a repeated request for the last item is still served from the store
        legacy = msg.get_type() == "MISSION_REQUEST"
        item = items[msg.seq]
        return [(item.to_legacy_message if legacy else item.to_message)(peer.sysid, peer.compid)]

    # -- both ---------------------------------------------------------------------------------

    def _on_ack(self, msg, peer: Peer, now_us: int) -> list:
        """The peer ends its transfer: any ACK of the downloaded type ends its download (the final ACK, or a
        cancel); only OPERATION_CANCELLED ends its upload, as PX4's mission manager. Over a jittered link a
        download's final ACK can arrive after the MISSION_COUNT the ground station sent next, and ending the
        upload on it left the ground station's items unanswered until it gave up."""
        up, down = self._upload, self._download
        if up is not None and up.peer == peer and msg.type == MavMissionResult.OPERATION_CANCELLED:
            self._end(up, None, MavMissionResult.OPERATION_CANCELLED)
        elif down is not None and down.peer == peer and msg.mission_type == down.mission_type:
            self._download = None
        else:
            self.ignored += 1
        return []

    def _on_clear_all(self, msg, peer: Peer, now_us: int) -> list:
        kind = msg.mission_type
        if kind != MavMissionType.ALL and kind not in self._capacities:
            return [self._ack(peer, MavMissionResult.UNSUPPORTED, kind)]
        if self._other_peer_busy(peer):
            return [self._ack(peer, MavMissionResult.DENIED, kind)]
        self._upload = self._download = None
        self._ended = None
        for cleared in (self._capacities if kind == MavMissionType.ALL else (kind,)):
            self._replace(cleared, ())
        return [self._ack(peer, MavMissionResult.ACCEPTED, kind)]

    def _on_set_current(self, msg, peer: Peer, now_us: int) -> list:
        """Success shows as MISSION_CURRENT with the new seq (the reporter sends it); failure as STATUSTEXT."""
        if self._store.set_current(msg.seq):
            return []
        return [_status(f"Mission set current: item {msg.seq} does not exist ({self._store.count} items)")]

    def _other_peer_busy(self, peer: Peer) -> bool:
        active = self._upload or self._download
        return active is not None and active.peer != peer

    def _ack(self, peer: Peer, result: int, mission_type: int = MavMissionType.MISSION):
        return mavlink.MAVLink_mission_ack_message(peer.sysid, peer.compid, result, mission_type)


def _status(text: str):
    return mavlink.MAVLink_statustext_message(MavSeverity.WARNING, text.encode()[:50])
