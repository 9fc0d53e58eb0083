"""Any well-formed message with any field values: the vehicle answers or ignores it, and never raises."""

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from tests.autopilot_process import in_process_vehicle, over_the_wire

pytestmark = pytest.mark.protocol

M = mavlink
floats = st.floats(allow_nan=True, allow_infinity=True, width=32)
int32 = st.integers(min_value=-(2**31), max_value=2**31 - 1)
uint8 = st.integers(min_value=0, max_value=255)
commands = st.one_of(st.sampled_from([
    M.MAV_CMD_COMPONENT_ARM_DISARM, M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_RETURN_TO_LAUNCH,
    M.MAV_CMD_DO_SET_MODE, M.MAV_CMD_DO_REPOSITION, M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_DO_SET_HOME,
    M.MAV_CMD_DO_FLIGHTTERMINATION, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAV_CMD_GET_MESSAGE_INTERVAL,
    M.MAV_CMD_REQUEST_MESSAGE, M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, M.MAV_CMD_MISSION_START,
]), st.integers(min_value=0, max_value=65535))

messages = st.one_of(
    st.builds(
        lambda c, p, t: M.MAVLink_command_long_message(1, t, c, 0, *p),
        commands,
        st.tuples(*[floats] * 7),
        st.sampled_from([0, 1]),
    ),
    st.builds(
        lambda c, f, p, x, y, z: M.MAVLink_command_int_message(1, 1, f, c, 0, 0, *p, x, y, z),
        commands,
        uint8,
        st.tuples(*[floats] * 4),
        int32,
        int32,
        floats,
    ),
    st.builds(lambda b, c: M.MAVLink_set_mode_message(1, b, c), uint8, st.integers(min_value=0, max_value=2**32 - 1)),
    st.builds(lambda n, v, t: M.MAVLink_param_set_message(1, 1, n, v, t), st.binary(max_size=16), floats, uint8),
    st.builds(
        lambda n, i: M.MAVLink_param_request_read_message(1, 1, n, i),
        st.binary(max_size=16),
        st.integers(min_value=-32768, max_value=32767),
    ),
    st.builds(lambda n: M.MAVLink_mission_count_message(1, 1, n, 0), st.integers(min_value=0, max_value=65535)),
    st.builds(
        lambda p: M.MAVLink_file_transfer_protocol_message(0, 1, 1, list(p)), st.binary(min_size=251, max_size=251)
    ),
)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(messages, min_size=1, max_size=8))
def test_arbitrary_field_values_never_raise(batch):
    vehicle = in_process_vehicle()
    now = 0
    for msg in batch:
        vehicle.handle(1, over_the_wire(msg), now)
        vehicle.step(now)
        now += 2000
    for _, out in vehicle.drain_outbox():
        out.pack(M.MAVLink(None, srcSystem=1, srcComponent=1))  # every reply is encodable
    assert all(math.isfinite(v) for v in vehicle.sim.state.pos_ned_m)
