"""Mission-protocol scenarios through the lossy relay (reliability.md section 7, numbers 1, 2, 4).

Each scenario takes a started autopilot, a relay and a client behind it, and the seed; it raises
AssertionError naming what failed, or returns its figures. Times are the vehicle's simulated seconds.
"""

import math
import struct
from collections import Counter

from pymavlink.dialects.v20 import common as mavlink

from sim.geodesy import DEFAULT_HOME
from tests.link_process import LinkClient

M = mavlink
LAT0, LON0 = round(DEFAULT_HOME[0] * 1e7), round(DEFAULT_HOME[1] * 1e7)
MISSION = 0
COUNT_RETRY_S = 1.5           # the spec's default timeout, before the vehicle's first request
ITEM_RETRY_S = 0.25           # the spec's timeout for plan items (the client's download requests)
SERVER_TIMEOUT_S = 5.0        # PX4's protocol timeout: a silent peer's transfer ends after it
# The final ACK lost, the client sends its last item again every COUNT_RETRY_S: ten of those round trips all
# lost (0.36^10, after the ACK's 0.2: 7e-6 an upload) is a stall; four (6 s) would be 0.3 % an upload.
STALLED_AFTER_S = 10 * COUNT_RETRY_S + 0.5
PROBE_PERIOD_S = 0.1          # the idle probe asks every 100 ms
ANSWER_LATE_S = 0.2           # an answer's arrival stamp after the vehicle's decision (see _idle_after_s)
SERVED_WITHIN_S = 10.0        # the probe served after the 5 s timeout, even with its path paused 0.4 s at 10x
TRANSFER_DEADLINE_S = 180.0   # scenario 1: ACK ACCEPTED within 180 s of simulated time


def mission_items(target: tuple[int, int], count: int, salt: int = 0) -> list[M.MAVLink_mission_item_int_message]:
    """Speed-tagged waypoints inside the open map; params and z exercise float32 bits; `salt` makes another mission."""
    out = []
    for seq in range(count):
        if seq % 2:
            out.append(M.MAVLink_mission_item_int_message(
                *target, seq, 2, M.MAV_CMD_DO_CHANGE_SPEED, 0, 1, 1.0, 0.5 + (seq + salt) / 997.0, -1.0, 0.0, 0, 0,
                math.nan, MISSION))
        else:
            out.append(M.MAVLink_mission_item_int_message(
                *target, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT, int(seq == 0), 1, 0.0,
                0.25 + seq / 4001.0, 0.0, math.nan, LAT0 + 900 + seq % 500 * 3, LON0 + 900 + seq % 500 * 5 + salt,
                1.0 + seq / 1000.0, MISSION))
    return out


def item_bytes(msg) -> tuple:
    """An item's fields with the floats as their float32 bits (NaN compares equal to itself)."""
    floats = struct.pack("<5f", msg.param1, msg.param2, msg.param3, msg.param4, msg.z)
    return (msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue, msg.x, msg.y, floats, msg.mission_type)


def addressed_to_me(client: LinkClient, kinds: tuple[str, ...]):
    own = client.mav.srcSystem
    return lambda msg: msg.get_type() in kinds and getattr(msg, "target_system", own) == own


def upload(client: LinkClient, target: tuple[int, int], items: list, stop_at: int | None = None,
           replace: dict | None = None, resume: bool = False, deadline_s: float = TRANSFER_DEADLINE_S,
           first_sent_s: dict[int, float] | None = None) -> tuple[int | None, Counter, float]:
    """Upload as a ground station does over a lossy link: resend MISSION_COUNT until the first request, answer
    every request, resend the last item if the final ACK seems lost. Returns (the MISSION_ACK result, how often
    the client was asked for each seq, simulated seconds taken). `stop_at`: return (None, ...) when that seq is
    first requested, sending nothing for it; `replace`: {seq: item} sent in place of the planned item;
    `resume`: the upload is under way already (no MISSION_COUNT); `deadline_s`: simulated seconds allowed;
    `first_sent_s`: filled with {seq: the client's time when it first sent that item}."""
    requests: Counter = Counter()
    started = heard_s = client.sim_time_s
    count = M.MAVLink_mission_count_message(*target, len(items), MISSION)
    if not resume:
        client.send(count)
    last_sent = None
    is_reply = addressed_to_me(client, ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"))
    while client.sim_time_s - started < deadline_s:
        msg = client.wait_for(is_reply, sim_timeout_s=COUNT_RETRY_S)
        if msg is None:
            if client.sim_time_s - heard_s > STALLED_AFTER_S:
                raise AssertionError(f"upload stalled after {sum(requests.values())} requests")
            if not requests and not resume:
                client.send(count)
            elif last_sent is not None:
                client.send(last_sent)  # our item, the next request or the final ACK was lost
            continue
        if msg.get_type() == "MISSION_ACK" and msg.type == M.MAV_MISSION_ACCEPTED and items and not requests \
                and not resume:
            # The last upload's: the vehicle answers a repeated last item with its ACK again, and a wait that
            # returned on another message (MISSION_CURRENT) left that second ACK queued. This upload's ACCEPTED
            # comes after its items were asked for.
            continue
        heard_s = client.sim_time_s
        if msg.get_type() == "MISSION_ACK":
            return msg.type, requests, msg.arrived_sim_s - started
        requests[msg.seq] += 1
        if stop_at is not None and msg.seq == stop_at:
            return None, requests, msg.arrived_sim_s - started
        if not 0 <= msg.seq < len(items):
            raise AssertionError(f"the vehicle requested seq {msg.seq} of a {len(items)}-item upload")
        last_sent = (replace or {}).get(msg.seq, items[msg.seq])
        client.send(last_sent)
        if first_sent_s is not None:
            first_sent_s.setdefault(msg.seq, client.sim_time_s)
    raise AssertionError(f"no MISSION_ACK within {deadline_s} s of simulated time")


def download(client: LinkClient, target: tuple[int, int]) -> tuple[list, float]:
    """MISSION_REQUEST_LIST, then each item by MISSION_REQUEST_INT, re-requested after ITEM_RETRY_S; the final ACK."""
    started = client.sim_time_s
    ask_list = every(client, ITEM_RETRY_S, M.MAVLink_mission_request_list_message(*target, MISSION))
    is_count = addressed_to_me(client, ("MISSION_COUNT",))
    count_msg = client.wait_for(is_count, sim_timeout_s=TRANSFER_DEADLINE_S, poke=ask_list)
    if count_msg is None:
        raise AssertionError("no MISSION_COUNT answered MISSION_REQUEST_LIST")
    got: list = []
    is_item = addressed_to_me(client, ("MISSION_ITEM_INT",))
    while len(got) < count_msg.count:
        seq = len(got)
        ask = every(client, ITEM_RETRY_S, M.MAVLink_mission_request_int_message(*target, seq, MISSION))
        msg = client.wait_for(lambda m, seq=seq: is_item(m) and m.seq == seq, sim_timeout_s=TRANSFER_DEADLINE_S,
                              poke=ask)
        if msg is None or client.sim_time_s - started > TRANSFER_DEADLINE_S:
            raise AssertionError(f"download stalled at item {seq} of {count_msg.count}")
        got.append(msg)
    client.send(M.MAVLink_mission_ack_message(*target, M.MAV_MISSION_ACCEPTED, MISSION))
    return got, client.sim_time_s - started


def every(client: LinkClient, period_s: float, msg):
    """A poke that sends `msg` now and then again each `period_s` of simulated time."""
    last = [-math.inf]

    def poke() -> None:
        if client.sim_time_s - last[0] >= period_s:
            last[0] = client.sim_time_s
            client.send(msg)
    return poke


def _accepted_upload(client: LinkClient, target, items) -> Counter:
    result, requests, _ = upload(client, target, items)
    assert result == M.MAV_MISSION_ACCEPTED, f"upload of {len(items)} items answered {result}"
    return requests


def lossy_500_items(client: LinkClient, target, seed: int) -> dict:
    """Scenario 1: 500 items up and down under LP(20, 25), byte for byte; how often each item was requested."""
    sent = mission_items(target, 500, salt=seed)
    result, requests, upload_s = upload(client, target, sent)
    assert result == M.MAV_MISSION_ACCEPTED, f"500-item upload answered {result}"
    assert sorted(requests) == list(range(500)), "some item was never requested"
    got, download_s = download(client, target)
    assert [item_bytes(m) for m in got] == [item_bytes(m) for m in sent], "the download differs from the upload"
    mean = sum(requests.values()) / 500
    # A server that waits out the round trip before asking again sends 1 / (0.8 * 0.8) = 1.56 requests per
    # item under LP(20, 25), of which the client hears 80%: 1.25 on average (0.03 standard error over 500
    # items). Asking again before the item could have arrived shows as more.
    assert mean <= 1.4, f"the client was asked {mean:.2f} times per item on average (1.25 expected under LP(20, 25))"
    # A 7th request of one item means its item was answered six times and lost six times: 0.2^6 = 6.4e-5 per
    # item even for a server that never asks early, so 3 % of 500-item uploads have one such item. Two in
    # one upload (0.05 %) is a server that re-asks too soon.
    over_6 = sorted(seq for seq, n in requests.items() if n > 6)
    assert len(over_6) <= 1, f"items {over_6} were requested more than 6 times ({max(requests.values())} at most)"
    return {"max_requests": max(requests.values()), "mean_requests": round(mean, 3),
            "items_over_6": len(over_6),
            "upload_s": round(upload_s, 1), "download_s": round(download_s, 1)}


def _idle_after_s(probe: LinkClient, target, since_s: float) -> tuple[float, float]:
    """Simulated seconds from `since_s` to the last DENIED answer to another system's MISSION_REQUEST_LIST (the
    server still busy) and to the MISSION_COUNT that served it, each by its answer's arrival stamp.

    The last DENIED bounds when the server gave the transfer up whatever this machine did to the path: a relay
    or a probe paused for 100 ms of wall time delays the next ask by a simulated second at speed-up 10, which
    moves the serving answer later but never a DENIED one."""
    is_count = addressed_to_me(probe, ("MISSION_COUNT",))
    is_ack = addressed_to_me(probe, ("MISSION_ACK",))
    busy_s = [since_s]

    def served(msg) -> bool:
        if is_ack(msg) and msg.type == M.MAV_MISSION_DENIED:
            busy_s[0] = max(busy_s[0], msg.arrived_sim_s)
        return is_count(msg)
    answer = probe.wait_for(served, sim_timeout_s=SERVED_WITHIN_S,
                            poke=every(probe, PROBE_PERIOD_S, M.MAVLink_mission_request_list_message(*target, MISSION)))
    assert answer is not None, f"the mission server was still busy {SERVED_WITHIN_S:g} s after the upload ended"
    return busy_s[0] - since_s, answer.arrived_sim_s - since_s


def aborted_upload(client: LinkClient, probe: LinkClient, target, seed: int, how: str) -> dict:
    """Scenario 2: mission A stored; a 200-item upload of B abandoned (silent gcs, cancel, or a bad item 57);
    A is still the mission, and the server serves another system again within 5 s."""
    mission_a = mission_items(target, 20, salt=seed)
    _accepted_upload(client, target, mission_a)
    # One sent just before the upload's ACK may arrive after it (the jitter reorders): wait for one that shows A.
    # MISSION_CURRENT comes at 1 Hz, a fifth of it lost: 7 s holds six sent after the ACK, all lost 0.2^6 = 6e-5
    # (3 s held two or three: 1 to 4 % of runs).
    shows_a = addressed_to_me(client, ("MISSION_CURRENT",))
    current = client.wait_for(lambda m: shows_a(m) and m.total == 20, sim_timeout_s=7.0)
    assert current is not None, "no MISSION_CURRENT showed mission A within 7 s"
    mission_b = mission_items(target, 200, salt=seed + 1)
    started_s = client.sim_time_s
    if how == "bad_item":
        bad = mission_items(target, 200, salt=seed + 1)[57]
        bad.command = 31000 + seed  # a user command number nothing implements: UNSUPPORTED
        result, _, elapsed_s = upload(client, target, mission_b, replace={57: bad})
        assert result in (M.MAV_MISSION_UNSUPPORTED, M.MAV_MISSION_ERROR), f"a bad item 57 was answered {result}"
    else:
        sent_s: dict[int, float] = {}
        result, requests, elapsed_s = upload(client, target, mission_b, stop_at=100, first_sent_s=sent_s)
        assert result is None, f"the upload ended {result} after {sum(requests.values())} requests, before item 100"
        if how == "cancel":
            client.send(M.MAVLink_mission_ack_message(*target, M.MAV_MISSION_OPERATION_CANCELLED, MISSION))
    aborted_s = started_s + elapsed_s
    busy_s, idle_s = _idle_after_s(probe, target, aborted_s)
    # A silent peer is given up SERVER_TIMEOUT_S after its last item, which the server heard before it asked for
    # the next one (`aborted_s`, stamped on that ask's arrival); a cancel or a refusal ends the upload at once.
    # A DENIED answer leaves the server at most 75 ms before it arrives, its stamp is the freshest of the 100 Hz
    # ATTITUDE that came before it (the jitter lets one sent 50 ms later overtake it), and `aborted_s` lags the
    # vehicle by that ask's 75 ms less the ATTITUDE's 25 ms: 0.11 s, and 0.2 s with the nine ATTITUDE before
    # that ask all lost (0.2^9). A server busy longer is denying the probe's asks every 100 ms.
    assert busy_s <= SERVER_TIMEOUT_S + ANSWER_LATE_S, \
        f"the server still denied another system {busy_s:.2f} s after the upload was {how}"
    gave_up_s = _gave_up_after_its_timeout(client, sent_s[99]) if how == "silent" else None
    got, _ = download(client, target)
    assert [item_bytes(m) for m in got] == [item_bytes(m) for m in mission_a], f"mission A changed after a {how} upload"
    # MISSION_CURRENT comes at 1 Hz, a fifth of it lost: none in 6 s happens once in 15,000 runs (0.2^6).
    after = client.wait_for(addressed_to_me(client, ("MISSION_CURRENT",)), sim_timeout_s=6.0)
    assert after is not None, f"no MISSION_CURRENT within 6 s after a {how} upload"
    assert (after.seq, after.total) == (current.seq, current.total), \
        f"MISSION_CURRENT changed from seq {current.seq} of {current.total} to {after.seq} of {after.total}"
    _accepted_upload(client, target, mission_b[:10])  # and a new upload succeeds at once
    return {"busy_for_s": round(busy_s, 2), "idle_after_s": round(idle_s, 2), "gave_up_s": gave_up_s}


def _gave_up_after_its_timeout(client: LinkClient, last_item_sent_s: float) -> float | None:
    """The vehicle's own word that it gave a silent upload up, MISSION_ACK OPERATION_CANCELLED, came no sooner
    than its timeout after the last item it heard (a fifth of those ACKs are lost: then there is nothing to check).

    The client's clock lags the vehicle's, so the item left no earlier than `last_item_sent_s` and took 25 ms or
    more; the ACK's stamp lags its arrival by the 75 ms of the freshest telemetry before it, 125 ms with the ten
    before that lost too (0.2^10 of some 200 a second): the ACK is stamped 4.9 s or more after the item was sent."""
    is_ack = addressed_to_me(client, ("MISSION_ACK",))
    gave_up = client.wait_for(lambda m: is_ack(m) and m.type == M.MAV_MISSION_OPERATION_CANCELLED, sim_timeout_s=0.5)
    if gave_up is not None:
        waited_s = gave_up.arrived_sim_s - last_item_sent_s
        assert waited_s >= SERVER_TIMEOUT_S - ANSWER_LATE_S, \
            f"the vehicle gave a silent upload up {waited_s:.2f} s after its last item, before its timeout"
        return round(waited_s, 2)
    return None


def competing_count(client: LinkClient, rival: LinkClient, target, seed: int) -> dict:
    """Scenario 4: during one system's upload another's MISSION_COUNT and MISSION_REQUEST_LIST are DENIED,
    and the first upload completes with its own items."""
    items = mission_items(target, 60, salt=seed)
    result, _, _ = upload(client, target, items, stop_at=20)
    assert result is None
    denied = set()
    is_ack = addressed_to_me(rival, ("MISSION_ACK", "MISSION_REQUEST_INT", "MISSION_COUNT"))
    probes = (M.MAVLink_mission_count_message(*target, 5, MISSION),
              M.MAVLink_mission_request_list_message(*target, MISSION))
    for probe in probes:
        answer = rival.wait_for(is_ack, sim_timeout_s=3.0, poke=every(rival, 0.25, probe))
        assert answer is not None, f"no answer to the rival's {probe.get_type()}"
        assert answer.get_type() == "MISSION_ACK" and answer.type == M.MAV_MISSION_DENIED, \
            f"the rival's {probe.get_type()} was answered {answer.get_type()} {getattr(answer, 'type', '')}"
        denied.add(probe.get_type())
    client.send(items[20])
    result, _, _ = upload(client, target, items, resume=True)
    assert result == M.MAV_MISSION_ACCEPTED, f"the first upload ended {result} after the rival was denied"
    got, _ = download(client, target)
    assert [item_bytes(m) for m in got] == [item_bytes(m) for m in items], "the first upload's items changed"
    return {"denied": len(denied)}

