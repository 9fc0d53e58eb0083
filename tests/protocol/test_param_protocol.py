"""The parameter protocol over the real ParamStore: list, read by index and name, set echo, bytewise INT32."""

import math
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from autopilot.param_protocol import ParamProtocol, ftp_nak, int_to_wire, wire_to_int
from autopilot.params import ParamStore, ParamType
from tests.autopilot_process import over_the_wire

pytestmark = pytest.mark.protocol

M = mavlink
SYS = 3


@pytest.fixture
def store():
    return ParamStore.default()


@pytest.fixture
def refusals():
    return []


@pytest.fixture
def protocol(store, refusals):
    return ParamProtocol(store, SYS, on_refusal=refusals.append)


def download(protocol):
    protocol.on_message(over_the_wire(M.MAVLink_param_request_list_message(SYS, 1)))
    values = []
    while protocol.streaming:
        values += protocol.tick()
    return values


def read(protocol, name="", index=-1):
    return protocol.on_message(over_the_wire(M.MAVLink_param_request_read_message(SYS, 1, name.encode(), index)))


def set_param(protocol, name, wire_value, wire_type):
    return protocol.on_message(over_the_wire(M.MAVLink_param_set_message(SYS, 1, name.encode(), wire_value, wire_type)))


def test_list_download_has_a_stable_count_and_every_index_once(protocol, store):
    first, second = download(protocol), download(protocol)
    assert [m.param_index for m in first] == list(range(store.count))
    assert {m.param_count for m in first} == {store.count}
    assert [m.param_id for m in first] == [m.param_id for m in second] == list(store.names())


def test_read_by_index_and_by_name_agree(protocol, store):
    index = store.index_of("MPC_XY_P")
    (by_name,) = read(protocol, "MPC_XY_P")
    (by_index,) = read(protocol, index=index)
    assert by_name.param_id == by_index.param_id == "MPC_XY_P"
    assert by_name.param_index == index and by_name.param_value == pytest.approx(store.get("MPC_XY_P"))
    assert by_name.param_type == M.MAV_PARAM_TYPE_REAL32


def test_an_unknown_name_gets_param_error(protocol):
    (error,) = read(protocol, "NO_SUCH_PARAM")
    assert error.get_msgId() == M.MAVLINK_MSG_ID_PARAM_ERROR
    assert (error.param_id, error.error, error.target_system, error.target_component) == ("NO_SUCH_PARAM", 1, 245, 190)


def test_a_float_set_is_echoed_and_stored(protocol, store):
    (echo,) = set_param(protocol, "MIS_TAKEOFF_ALT", 4.0, M.MAV_PARAM_TYPE_REAL32)
    assert (echo.param_id, echo.param_value, echo.param_type) == ("MIS_TAKEOFF_ALT", 4.0, M.MAV_PARAM_TYPE_REAL32)
    assert store.get("MIS_TAKEOFF_ALT") == 4.0


def test_a_refused_set_is_echoed_with_the_old_value_and_explained(protocol, store, refusals):
    before = store.version
    (echo,) = set_param(protocol, "MIS_TAKEOFF_ALT", 1000.0, M.MAV_PARAM_TYPE_REAL32)
    assert echo.param_value == 2.5 and store.get("MIS_TAKEOFF_ALT") == 2.5 and store.version == before
    (refusal,) = refusals
    assert refusal.name == "MIS_TAKEOFF_ALT" and "outside" in refusal.reason
    (nan_echo,) = set_param(protocol, "MIS_TAKEOFF_ALT", math.nan, M.MAV_PARAM_TYPE_REAL32)
    assert nan_echo.param_value == 2.5 and len(refusals) == 2


def test_int32_travels_bytewise_in_both_directions(protocol, store):
    int_names = [n for n in store.names() if store.spec(n).type is ParamType.INT32]
    (value,) = read(protocol, "MAV_SYS_ID")
    assert "MAV_SYS_ID" in int_names and value.param_type == M.MAV_PARAM_TYPE_INT32
    assert wire_to_int(value.param_value) == 1
    assert value.param_value == pytest.approx(1.4e-45, abs=1e-46)  # the float whose bits are int 1
    (echo,) = set_param(protocol, "MAV_SYS_ID", int_to_wire(7), M.MAV_PARAM_TYPE_INT32)
    assert store.get("MAV_SYS_ID") == 7 and wire_to_int(echo.param_value) == 7


def _is_signalling_nan_pattern(value: int) -> bool:
    bits = value & 0xFFFFFFFF
    return (bits & 0x7F800000) == 0x7F800000 and (bits & 0x007FFFFF) != 0 and not bits & 0x00400000


@given(st.integers(min_value=-(2**31), max_value=2**31 - 1).filter(lambda v: not _is_signalling_nan_pattern(v)))
def test_bytewise_encoding_round_trips_int32(value):
    # Bit patterns of signalling NaNs are quietened by any trip through a Python float (pymavlink's
    # field type too); every INT32 parameter's range lies far from them.
    assert wire_to_int(int_to_wire(value)) == value


def test_messages_for_another_system_are_ignored(protocol, store):
    msg = over_the_wire(M.MAVLink_param_set_message(SYS + 1, 1, b"MIS_TAKEOFF_ALT", 4.0, M.MAV_PARAM_TYPE_REAL32))
    assert protocol.on_message(msg) == [] and store.get("MIS_TAKEOFF_ALT") == 2.5


def test_a_full_length_name_is_read_without_a_terminator(protocol, store):
    sixteen = next(n for n in store.names() if len(n) == 16)
    (value,) = read(protocol, sixteen)
    assert value.param_id == sixteen


def test_an_ftp_request_is_answered_with_a_nak_naming_the_opcode(protocol):
    request = struct.pack("<HBBBBBBI", 7, 0, 4, 0, 0, 0, 0, 0).ljust(251, b"\x00")  # OpenFileRO
    nak = ftp_nak(over_the_wire(M.MAVLink_file_transfer_protocol_message(0, SYS, 1, list(request))), SYS)
    seq, _, opcode, size, req_opcode = struct.unpack_from("<HBBBB", bytes(nak.payload))
    assert (seq, opcode, size, req_opcode, nak.payload[12]) == (8, 129, 1, 4, 10)
    assert (nak.target_system, nak.target_component) == (245, 190)
