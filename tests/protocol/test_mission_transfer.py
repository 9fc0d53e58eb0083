"""MissionUploader / MissionDownloader against the real MissionServer, wired in memory through a lossy channel.

Every message is MAVLink 2 encoded and decoded on the way; time is a fake clock stepped in
10 ms ticks. The scenarios include the ones MAVSDK's mission transfer client tests name.
"""

import dataclasses
import math
import struct
from collections.abc import Callable

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mission.protocol import MissionServer
from autopilot.mission.store import MissionStore
from autopilot.mission.validation import ItemValidator
from gcs.link.exchange import Message
from gcs.link.mission_transfer import (
    RETRIES_WHILE_THE_VEHICLE_WAITS,
    VEHICLE_TRANSFER_TIMEOUT_US,
    MissionDownloader,
    MissionUploader,
    Target,
)
from sim.mavlink import MissionItem
from tests.protocol.test_mission_server import GCS, LAT0, LON0, VEHICLE, map_frames, wire

pytestmark = pytest.mark.protocol

TICK_US = 10_000
TARGET = Target(*VEHICLE, own_sysid=GCS[0], own_compid=GCS[1])


def items_of(n: int) -> list[MissionItem]:
    """A takeoff, then waypoints each preceded by a speed change, ending with a land: n items."""
    out = [MissionItem(0, 6, 22, 1, 1, math.nan, math.nan, math.nan, math.nan, LAT0, LON0, 2.5)]
    while len(out) < n - 1:
        seq = len(out)
        if seq % 2:
            out.append(MissionItem(seq, 2, 178, 0, 1, 1.0, 1.0 + 0.001 * seq, -1.0, 0.0, 0, 0, math.nan))
        else:
            out.append(
                MissionItem(seq, 6, 16, 0, 1, 0.0, 0.5, 0.0, math.nan, LAT0 + 3 * seq, LON0 - 2 * seq, 2.5 + 1e-4 * seq)
            )
    out.append(MissionItem(n - 1, 6, 21, 0, 1, math.nan, math.nan, math.nan, math.nan, 0, 0, 0.0))
    return out


class Channel:
    """Carries messages one way, dropping each with probability `loss` and delaying them by `delay_us`."""

    def __init__(self, src, rng: np.random.Generator | None = None, loss: float = 0.0, delay_us: int = 20_000) -> None:
        self._src, self._rng, self._loss, self._delay_us = src, rng, loss, delay_us
        self._queue: list[tuple[int, object]] = []
        self.sent = []

    def put(self, msgs, now_us: int) -> None:
        for msg in msgs:
            self.sent.append(msg)
            if self._rng is None or self._rng.random() >= self._loss:
                self._queue.append((now_us + self._delay_us, wire(msg, self._src)))

    def due(self, now_us: int) -> list:
        ready = [m for t, m in self._queue if t <= now_us]
        self._queue = [(t, m) for t, m in self._queue if t > now_us]
        return ready


def run(client, server: MissionServer, limit_us: int, up: Channel | None = None, down: Channel | None = None,
        deaf=lambda msg: False) -> int:
    """Step client and server until the client is done (or limit_us); returns the simulated time used."""
    up = up or Channel(GCS)
    down = down or Channel(VEHICLE)
    now_us = 0
    while not client.done and now_us < limit_us:
        for msg in up.due(now_us):
            if not deaf(msg):
                down.put(server.on_message(msg, now_us), now_us)
        down.put(server.tick(now_us), now_us)
        for msg in down.due(now_us):
            up.put(client.on_message(msg, now_us), now_us)
        up.put(client.tick(now_us), now_us)
        now_us += TICK_US
    return now_us


def new_server(store: MissionStore | None = None) -> MissionServer:
    return MissionServer(store or MissionStore(), ItemValidator(map_frames()), *VEHICLE)


@pytest.mark.parametrize("seed", range(5))
def test_upload_and_download_over_a_lossy_link_give_back_the_same_items(seed):
    """20% loss each way (reliability scenario 1), with the flight's retries: MAVSDK's 5 give up about once per
    500 steps at this loss."""
    rng = np.random.default_rng(seed)
    items = items_of(200)
    store = MissionStore()
    server = new_server(store)
    uploader = MissionUploader(items, TARGET, retries=RETRIES_WHILE_THE_VEHICLE_WAITS)
    run(uploader, server, 300_000_000, Channel(GCS, rng, 0.2), Channel(VEHICLE, rng, 0.2))
    assert uploader.succeeded, uploader.error
    downloader = MissionDownloader(TARGET, retries=RETRIES_WHILE_THE_VEHICLE_WAITS)
    run(downloader, server, 300_000_000, Channel(GCS, rng, 0.2), Channel(VEHICLE, rng, 0.2))
    assert downloader.succeeded, downloader.error
    assert [repr(i) for i in downloader.items] == [repr(i) for i in _as_float32(items)]


def _as_float32(items: list[MissionItem]) -> list[MissionItem]:
    """The items as MISSION_ITEM_INT carries them: params and z are float32 on the wire."""
    def f32(v: float) -> float:
        return struct.unpack("<f", struct.pack("<f", v))[0]
    return [dataclasses.replace(it, param1=f32(it.param1), param2=f32(it.param2), param3=f32(it.param3),
                                param4=f32(it.param4), z=f32(it.z)) for it in items]


def test_upload_resends_mission_count_until_requested_then_gives_up_after_retries():
    uploader = MissionUploader(items_of(4), TARGET)
    up = Channel(GCS)
    used_us = run(uploader, new_server(), 10_000_000, up=up, deaf=lambda msg: True)
    assert uploader.done and not uploader.succeeded and "retries" in uploader.error
    assert [m.get_type() for m in up.sent] == ["MISSION_COUNT"] * 6
    assert 3_000_000 <= used_us <= 3_100_000


def test_upload_resends_mission_items_but_gives_up_after_some_retries():
    """UploadMissionResendsMissionItemsButGivesUpAfterSomeRetries: the vehicle never hears item 1."""
    uploader = MissionUploader(items_of(4), TARGET)
    up = Channel(GCS)
    run(
        uploader,
        new_server(),
        10_000_000,
        up=up,
        deaf=lambda msg: msg.get_type() == "MISSION_ITEM_INT" and msg.seq == 1,
    )
    assert uploader.done and not uploader.succeeded
    resent = [m.seq for m in up.sent if m.get_type() == "MISSION_ITEM_INT"]
    assert resent.count(1) >= 5 and max(resent) == 1


def test_upload_ack_arriving_too_early_is_a_protocol_error():
    """UploadMissionAckArrivesTooEarly."""
    uploader = MissionUploader(items_of(3), TARGET)
    uploader.tick(0)
    uploader.on_message(wire(mavlink.MAVLink_mission_request_int_message(*GCS, 0, 0), VEHICLE), 1)
    uploader.on_message(wire(mavlink.MAVLink_mission_ack_message(*GCS, 0, 0), VEHICLE), 2)
    assert uploader.done and not uploader.succeeded and "only 1 of 3" in uploader.error


def test_upload_does_not_crash_on_random_messages(rng):
    """UploadMissionDoesNotCrashOnRandomMessages: unrelated or foreign messages change nothing."""
    uploader = MissionUploader(items_of(3), TARGET)
    noise = [
        mavlink.MAVLink_heartbeat_message(2, 12, 0, 0, 0, 3),
        mavlink.MAVLink_mission_ack_message(*GCS, 1, mavlink.MAV_MISSION_TYPE_FENCE),
        mavlink.MAVLink_mission_request_int_message(*GCS, 2, mavlink.MAV_MISSION_TYPE_RALLY),
        mavlink.MAVLink_mission_request_int_message(99, 99, 1, 0),
        mavlink.MAVLink_mission_ack_message(*GCS, 1, 0),
    ]
    uploader.tick(0)
    for i in range(200):
        msg = noise[int(rng.integers(len(noise)))]
        sender = (7, 1) if msg.get_type() == "MISSION_ACK" and msg.mission_type == 0 else VEHICLE
        assert uploader.on_message(wire(msg, sender), i) == []
    assert not uploader.done
    run(uploader, new_server(), 5_000_000)
    assert uploader.succeeded


def test_upload_can_be_cancelled_and_the_vehicle_keeps_its_mission():
    """UploadMissionCanBeCancelled."""
    store = MissionStore()
    server = new_server(store)
    assert run(MissionUploader(items_of(5), TARGET), server, 5_000_000) and store.count == 5
    before = store.mission
    uploader = MissionUploader(items_of(9), TARGET)
    down = Channel(VEHICLE)
    now = 0
    for msg in uploader.tick(now):
        down.put(server.on_message(wire(msg, GCS), now), now)
    (cancel,) = uploader.cancel(now)
    assert cancel.type == mavlink.MAV_MISSION_OPERATION_CANCELLED and uploader.done and not uploader.succeeded
    server.on_message(wire(cancel, GCS), now)
    assert store.mission is before and not server.busy


@pytest.mark.parametrize("items, problem", [
    ([], "no mission items"),
    ([MissionItem(1, 6, 16, 1, 1, 0.0, 0.0, 0.0, 0.0, LAT0, LON0, 2.0)], "seq 1"),
    ([MissionItem(0, 6, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, LAT0, LON0, 2.0)], "exactly one"),
    ([MissionItem(i, 6, 16, 1, 1, 0.0, 0.0, 0.0, 0.0, LAT0, LON0, 2.0) for i in range(2)], "exactly one"),
])
def test_upload_refuses_a_malformed_plan_before_sending(items, problem):
    """MAVSDK's local checks: no items, wrong sequence, no current, two currents."""
    uploader = MissionUploader(items, TARGET)
    assert uploader.done and problem in uploader.error and uploader.tick(0) == []


def test_upload_reports_the_vehicles_specific_refusal():
    items = items_of(4)
    items[2] = MissionItem(2, 6, 16, 0, 1, 0.0, 0.0, 0.0, math.nan, 91 * 10**7, LON0, 2.0)
    uploader = MissionUploader(items, TARGET)
    run(uploader, new_server(), 5_000_000)
    assert uploader.result == mavlink.MAV_MISSION_INVALID_PARAM5_X and "MAV_MISSION_INVALID_PARAM5_X" in uploader.error


def test_upload_recovers_a_lost_final_ack_by_resending_the_last_item():
    store = MissionStore()
    uploader = MissionUploader(items_of(3), TARGET)
    first_ack = []
    run(uploader, new_server(store), 10_000_000, down=_DropFirst(VEHICLE, "MISSION_ACK", first_ack))
    assert uploader.succeeded and first_ack and store.count == 3


class _DropFirst(Channel):
    def __init__(self, src, kind: str, dropped: list) -> None:
        super().__init__(src)
        self._kind, self._dropped = kind, dropped

    def put(self, msgs, now_us: int) -> None:
        for msg in msgs:
            if msg.get_type() == self._kind and not self._dropped:
                self._dropped.append(msg)
                continue
            super().put([msg], now_us)


def test_download_has_no_duplicates_when_items_arrive_twice():
    """DownloadMissionDoesntHaveDuplicates: every reply delivered twice still gives each item once."""
    store = MissionStore()
    server = new_server(store)
    run(MissionUploader(items_of(6), TARGET), server, 5_000_000)
    downloader = MissionDownloader(TARGET)
    run(downloader, server, 5_000_000, down=_Twice(VEHICLE))
    assert downloader.succeeded and [i.seq for i in downloader.items] == list(range(6))


class _Twice(Channel):
    def put(self, msgs, now_us: int) -> None:
        super().put(list(msgs) * 2, now_us)


def test_download_resends_requests_and_times_out_eventually():
    """DownloadMissionResendsMissionRequestsAndTimesOutEventually."""
    store = MissionStore()
    server = new_server(store)
    run(MissionUploader(items_of(4), TARGET), server, 5_000_000)
    downloader = MissionDownloader(TARGET)
    up = Channel(GCS)
    run(
        downloader, server, 10_000_000, up=up, deaf=lambda msg: msg.get_type() == "MISSION_REQUEST_INT" and msg.seq == 2
    )
    assert downloader.done and not downloader.succeeded and downloader.items == []
    requests = [m.seq for m in up.sent if m.get_type() == "MISSION_REQUEST_INT"]
    assert requests.count(2) == 6 and up.sent[-1].get_type() == "MISSION_ACK"


def test_the_flights_retries_outlast_six_losses_in_a_row_and_give_up_before_the_vehicle_would():
    """Six requests for one item lost in a row end MAVSDK's 5 retries (one 92-item download in 5 over LP(20, 25));
    the flight's retries ask on, and give up as the vehicle does, after 5 s of silence."""
    store = MissionStore()
    server = new_server(store)
    run(MissionUploader(items_of(6), TARGET), server, 5_000_000)

    def lose_six_requests_for_item_3() -> Callable[[Message], bool]:
        lost: list[Message] = []

        def deaf(msg: Message) -> bool:
            if msg.get_type() == "MISSION_REQUEST_INT" and msg.seq == 3 and len(lost) < 6:
                lost.append(msg)
                return True
            return False
        return deaf

    mavsdk_like = MissionDownloader(TARGET)
    run(mavsdk_like, server, 20_000_000, deaf=lose_six_requests_for_item_3())
    assert mavsdk_like.done and not mavsdk_like.succeeded
    patient = MissionDownloader(TARGET, retries=RETRIES_WHILE_THE_VEHICLE_WAITS)
    run(patient, server, 20_000_000, deaf=lose_six_requests_for_item_3())
    assert patient.succeeded and [i.seq for i in patient.items] == list(range(6))
    silent = MissionDownloader(TARGET, retries=RETRIES_WHILE_THE_VEHICLE_WAITS)
    up = Channel(GCS)
    used_us = run(silent, server, 20_000_000, up=up, deaf=lambda msg: msg.get_type() == "MISSION_REQUEST_INT")
    assert silent.done and not silent.succeeded
    assert [m.get_type() for m in up.sent].count("MISSION_REQUEST_INT") == 10
    assert abs(used_us - VEHICLE_TRANSFER_TIMEOUT_US) < 100_000, used_us  # the first request came 40 ms in


def test_download_of_an_empty_mission_acks_at_once():
    downloader = MissionDownloader(TARGET)
    up = Channel(GCS)
    run(downloader, new_server(), 1_000_000, up=up)
    assert downloader.succeeded and downloader.items == [] and up.sent[-1].get_type() == "MISSION_ACK"


def test_a_thousand_items_transfer_both_ways_on_a_clean_link():
    store = MissionStore()
    server = new_server(store)
    uploader = MissionUploader(items_of(1000), TARGET)
    run(uploader, server, 200_000_000)
    downloader = MissionDownloader(TARGET)
    run(downloader, server, 200_000_000)
    assert uploader.succeeded and downloader.succeeded and len(downloader.items) == 1000


def test_cancelling_a_finished_upload_changes_nothing():
    uploader = MissionUploader(items_of(3), TARGET)
    run(uploader, new_server(), 5_000_000)
    assert uploader.cancel(6_000_000) == [] and uploader.succeeded and uploader.error is None
