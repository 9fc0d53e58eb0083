"""Parameter and command scenarios through the lossy relay (reliability.md section 7, numbers 7 and 8)."""

import math
import re
import struct

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from autopilot.params import ParamStore
from tests.link_process import LinkClient
from tests.link_scenarios.mission import ITEM_RETRY_S, every

M = mavlink
SETS = 200
REFUSED_EVERY = 10   # every 10th PARAM_SET asks for a value outside the parameter's range
COMMANDS = 60
LINGER_S = 1.0       # how long to listen for stray ACKs after the last one


def _float_bits(value: float) -> bytes:
    return struct.pack("<f", value)


def _name(msg) -> str:
    raw = msg.param_id
    return (raw.decode("ascii", "replace") if isinstance(raw, bytes) else raw).split("\x00", 1)[0]


def param_table(client: LinkClient, target) -> dict[int, M.MAVLink_param_value_message]:
    """The whole list: PARAM_REQUEST_LIST (again each second until it starts), then each missing index by
    PARAM_REQUEST_READ, as QGC recovers."""
    values: dict[int, M.MAVLink_param_value_message] = {}
    counts: set[int] = set()
    is_value = lambda m: m.get_type() == "PARAM_VALUE"  # noqa: E731
    ask = every(client, 1.0, M.MAVLink_param_request_list_message(*target))  # until the list starts
    msg = client.wait_for(is_value, sim_timeout_s=10.0, poke=ask)
    while msg is not None:
        counts.add(msg.param_count)
        values[msg.param_index] = msg
        msg = client.wait_for(is_value, sim_timeout_s=1.0)
    assert len(counts) == 1, f"param_count was not stable: {sorted(counts)}"
    (count,) = counts
    for index in range(count):
        if index in values:
            continue
        read = M.MAVLink_param_request_read_message(*target, b"", index)
        last = [-math.inf]

        def poke(read=read, last=last) -> None:
            if client.sim_time_s - last[0] >= ITEM_RETRY_S:
                last[0] = client.sim_time_s
                client.send(read)
        msg = client.wait_for(lambda m, i=index: m.get_type() == "PARAM_VALUE" and m.param_index == i,
                              sim_timeout_s=10.0, poke=poke)
        assert msg is not None, f"parameter index {index} could not be read"
        counts.add(msg.param_count)
        values[index] = msg
    assert counts == {count}, f"param_count changed during recovery: {sorted(counts)}"
    assert sorted(values) == list(range(count))
    return values


def lossy_parameters(client: LinkClient, target, seed: int) -> dict:
    """Scenario 7: 200 PARAM_SETs under LP(20, 25), each retried until its PARAM_VALUE echo; refused ones echo
    the old value; the full list recovers by index with a stable count and the values set, bit for bit."""
    table = param_table(client, target)
    floats = [table[i] for i in sorted(table) if table[i].param_type == M.MAV_PARAM_TYPE_REAL32]
    rng = np.random.default_rng(seed)
    specs = ParamStore.default()
    expected = {_name(m): m.param_value for m in floats}
    retries = 0
    for i in range(SETS):
        param = floats[int(rng.integers(len(floats)))]
        name = _name(param)
        old = expected[name]
        refused = i % REFUSED_EVERY == REFUSED_EVERY - 1
        spec = specs.spec(name)
        value = float(np.float32(spec.min_value - 1.0 if refused else rng.uniform(spec.min_value, spec.max_value)))
        set_msg = M.MAVLink_param_set_message(*target, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
        last = [-math.inf]

        def poke(set_msg=set_msg, last=last) -> None:
            nonlocal retries
            if client.sim_time_s - last[0] >= ITEM_RETRY_S:
                retries += last[0] != -math.inf
                last[0] = client.sim_time_s
                client.send(set_msg)
        want = old if refused else value
        echoes: list[float] = []

        def is_echo(m, name=name, want=want, echoes=echoes) -> bool:
            if m.get_type() != "PARAM_VALUE" or _name(m) != name:
                return False
            echoes.append(m.param_value)
            return _float_bits(m.param_value) == _float_bits(want)
        echo = client.wait_for(is_echo, sim_timeout_s=10.0, poke=poke)
        what = "refused: the old value" if refused else "accepted"
        assert echo is not None, f"PARAM_SET {name} = {value} echoed {echoes} ({what} {want} expected)"
        expected[name] = want
    after = param_table(client, target)
    assert len(after) == len(table)
    for msg in after.values():
        if _name(msg) in expected:
            assert _float_bits(msg.param_value) == _float_bits(expected[_name(msg)]), f"{_name(msg)} read back changed"
    return {"set_retries": retries, "params": len(after)}


def _relayed_up(summary: str) -> int:
    """Datagrams the relay delivered ground -> vehicle, from its summary line."""
    match = re.search(r"up (\d+)>(\d+)", summary)
    assert match, f"no counts in the relay's summary: {summary!r}"
    return int(match.group(2))


def lossy_commands(client: LinkClient, target, seed: int, stop_relay) -> dict:
    """Scenario 8 under loss on the way up (a clean way down, so every ACK the vehicle sends is seen):
    every received command gets exactly one ACK, for this sender; an arm command sent three times runs once."""
    rng = np.random.default_rng(seed)
    acks = 0
    sends = 0
    is_ack = lambda m: m.get_type() == "COMMAND_ACK"  # noqa: E731
    for i in range(COMMANDS):
        speed = round(1.0 + (i % 50) * 0.1 + rng.random() * 0.01, 4)  # distinct: no command repeats the one before
        command = M.MAVLink_command_long_message(*target, M.MAV_CMD_DO_CHANGE_SPEED, 0, 1, speed, -1, 0, 0, 0, 0)
        last = [-math.inf]

        def poke(command=command, last=last) -> None:
            nonlocal sends
            if client.sim_time_s - last[0] >= 2 * ITEM_RETRY_S:
                last[0] = client.sim_time_s
                sends += 1
                client.send(command)
        ack = client.wait_for(is_ack, sim_timeout_s=10.0, poke=poke)
        assert ack is not None, f"command {i} was never acknowledged"
        acks += 1
        assert (ack.command, ack.result) == (M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_RESULT_ACCEPTED)
        assert (ack.target_system, ack.target_component) == (client.mav.srcSystem, client.mav.srcComponent)
    command_sends = sends
    arm = M.MAVLink_command_long_message(*target, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    for _ in range(2):  # MAVSDK resends an unanswered command unchanged (confirmation 0)
        client.send(arm)
        sends += 1
    armed_texts = 0
    last_arm = [client.sim_time_s]
    seen_arm_ack = False

    def resend_arm() -> None:
        nonlocal sends
        if not seen_arm_ack and client.sim_time_s - last_arm[0] >= 2 * ITEM_RETRY_S:
            last_arm[0] = client.sim_time_s
            sends += 1
            client.send(arm)
    while (msg := client.wait_for(lambda m: m.get_type() in ("COMMAND_ACK", "STATUSTEXT"), sim_timeout_s=LINGER_S,
                                  poke=resend_arm)) or not seen_arm_ack:
        if msg is None:
            continue
        if msg.get_type() == "COMMAND_ACK":
            acks += 1
            seen_arm_ack = True
            assert msg.result == M.MAV_RESULT_ACCEPTED, f"the repeated arm command was answered {msg.result}"
        elif msg.text.startswith("Armed"):
            armed_texts += 1
    received = _relayed_up(stop_relay())
    assert acks == received, f"{received} commands reached the vehicle and {acks} ACKs came back"
    assert armed_texts == 1, f"an arm command sent {sends - command_sends} times armed {armed_texts} times"
    return {"commands_received": received, "sends": sends}
