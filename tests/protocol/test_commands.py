"""Command dispatch through the real Vehicle with a fake clock: every result code, one ACK each, targeting, dedup."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import FlightMode, MavResult
from tests.autopilot_process import in_process_vehicle, over_the_wire

pytestmark = pytest.mark.protocol

M = mavlink
NAN = math.nan
SYS = 1


def command_long(command, *params, target_system=SYS, target_component=1):
    p = list(params) + [NAN] * (7 - len(params))
    return over_the_wire(M.MAVLink_command_long_message(target_system, target_component, command, 0, *p))


def command_int(command, frame, p1=NAN, p2=NAN, p3=NAN, p4=NAN, x=0, y=0, z=NAN):
    return over_the_wire(M.MAVLink_command_int_message(SYS, 1, frame, command, 0, 0, p1, p2, p3, p4, x, y, z))


def send(vehicle, msg, now_us=0, link=1):
    vehicle.handle(link, msg, now_us)
    return vehicle.drain_outbox()


def acks(outbox):
    return [m for _, m in outbox if m.get_msgId() == M.MAVLINK_MSG_ID_COMMAND_ACK]


def the_ack(outbox):
    (ack,) = acks(outbox)
    return ack


def run(vehicle, start_us, seconds):
    now = start_us
    for _ in range(int(seconds * 500)):
        vehicle.step(now)
        now += 2000
    vehicle.drain_outbox()
    return now


@pytest.fixture
def vehicle():
    return in_process_vehicle()


def test_arm_is_accepted_and_acknowledged_to_the_requester(vehicle):
    ack = the_ack(send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)))
    assert (ack.command, ack.result) == (M.MAV_CMD_COMPONENT_ARM_DISARM, M.MAV_RESULT_ACCEPTED)
    assert (ack.target_system, ack.target_component) == (245, 190)
    assert vehicle.commander.armed


def test_takeoff_while_disarmed_is_temporarily_rejected_with_a_statustext(vehicle):
    out = send(vehicle, command_long(M.MAV_CMD_NAV_TAKEOFF))
    assert the_ack(out).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    texts = [m.text for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_STATUSTEXT]
    assert texts == ["Takeoff denied: arm first"]


def test_an_invalid_arm_parameter_is_denied(vehicle):
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 2))).result == M.MAV_RESULT_DENIED
    assert not vehicle.commander.armed


@pytest.mark.parametrize("command", [M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 31337])
def test_unknown_commands_are_unsupported(vehicle, command):
    assert the_ack(send(vehicle, command_long(command, 1))).result == M.MAV_RESULT_UNSUPPORTED


def test_a_heartbeat_rate_change_fails(vehicle):
    ack = the_ack(send(vehicle, command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HEARTBEAT, 100000)))
    assert ack.result == M.MAV_RESULT_FAILED


def test_a_reposition_in_a_local_frame_is_an_unsupported_frame(vehicle):
    ack = the_ack(send(vehicle, command_int(M.MAV_CMD_DO_REPOSITION, M.MAV_FRAME_LOCAL_NED, x=10, y=10, z=-2)))
    assert ack.result == MavResult.COMMAND_UNSUPPORTED_MAV_FRAME


def test_mission_commands_are_unsupported_until_a_mission_component_is_attached(vehicle):
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_MISSION_START, 0, 0))).result == M.MAV_RESULT_UNSUPPORTED
    mode = command_long(M.MAV_CMD_DO_SET_MODE, 1, 4, 4)
    out = send(vehicle, mode)
    assert the_ack(out).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert vehicle.commander.mode is FlightMode.LOITER


def test_commands_for_another_system_or_component_get_no_ack(vehicle):
    assert acks(send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1, target_system=7))) == []
    assert acks(send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1, target_component=50))) == []
    assert not vehicle.commander.armed
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1, target_component=0))).result == 0


def test_capabilities_request_is_answered_with_target_system_zero(vehicle):
    out = send(vehicle, command_long(M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1, target_system=0))
    versions = [m for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION]
    assert len(versions) == 1 and the_ack(out).result == M.MAV_RESULT_ACCEPTED


def test_request_message_sends_the_message_once_and_accepts(vehicle):
    out = send(vehicle, command_long(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION))
    (version,) = [m for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION]
    assert version.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    assert version.capabilities & M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    assert not version.capabilities & M.MAV_PROTOCOL_CAPABILITY_FTP
    assert version.uid != 0 and the_ack(out).result == M.MAV_RESULT_ACCEPTED
    home = send(vehicle, command_long(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_HOME_POSITION))
    assert [m.get_msgId() for _, m in home] == [M.MAVLINK_MSG_ID_HOME_POSITION, M.MAVLINK_MSG_ID_COMMAND_ACK]


def test_requests_for_messages_we_cannot_build_are_denied_at_once(vehicle):
    for msg_id in (300, 395, 397, 435):  # PROTOCOL_VERSION, COMPONENT_INFORMATION/METADATA, AVAILABLE_MODES
        out = send(vehicle, command_long(M.MAV_CMD_REQUEST_MESSAGE, msg_id))
        assert [m.get_msgId() for _, m in out] == [M.MAVLINK_MSG_ID_COMMAND_ACK]
        assert the_ack(out).result == M.MAV_RESULT_DENIED


def test_get_message_interval_reports_the_link_rates(vehicle):
    out = send(vehicle, command_long(M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE), link=1)
    (interval,) = [m for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_MESSAGE_INTERVAL]
    assert interval.interval_us == 10_000  # 100 Hz on the API (onboard) link
    assert (
        the_ack(send(vehicle, command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, -1))).result == 0
    )
    out = send(vehicle, command_long(M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE))
    assert [m.interval_us for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_MESSAGE_INTERVAL] == [-1]
    out = send(vehicle, command_long(M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE), link=0)
    assert [m.interval_us for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_MESSAGE_INTERVAL] == [20_000]


@pytest.mark.parametrize("command, params", [(M.MAV_CMD_GET_MESSAGE_INTERVAL, (65536,)),
                                             (M.MAV_CMD_REQUEST_MESSAGE, (M.MAVLINK_MSG_ID_MESSAGE_INTERVAL, 70_000))])
def test_an_interval_for_an_id_message_interval_cannot_carry_is_denied(vehicle, command, params):
    out = send(vehicle, command_long(command, *params))
    assert the_ack(out).result == M.MAV_RESULT_DENIED
    assert not [m for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_MESSAGE_INTERVAL]


def test_a_retransmitted_command_runs_once_and_is_acknowledged_again(vehicle):
    send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    first = send(vehicle, command_long(M.MAV_CMD_NAV_TAKEOFF), now_us=100_000)
    again = send(vehicle, command_long(M.MAV_CMD_NAV_TAKEOFF), now_us=600_000)
    assert the_ack(first).result == the_ack(again).result == M.MAV_RESULT_ACCEPTED
    assert vehicle.commands.duplicates == 1
    started = [m.text for _, m in first + again if m.get_msgId() == M.MAVLINK_MSG_ID_STATUSTEXT]
    assert started == ["Takeoff to 2.50 m above home"]  # the ground station prints heights as 2.50 m too


def test_a_request_retransmitted_with_confirmation_1_is_acknowledged_again_not_run_again(vehicle):
    request = (M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    first = send(vehicle, command_long(*request))
    again = send(vehicle, over_the_wire(M.MAVLink_command_long_message(SYS, 1, *request[:1], 1, request[1],
                                                                       *[NAN] * 6)), now_us=500_000)
    versions = [m for _, m in first + again if m.get_msgId() == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION]
    assert len(versions) == 1 and the_ack(again).result == M.MAV_RESULT_ACCEPTED
    asked_anew = send(vehicle, command_long(*request), now_us=1_000_000)  # confirmation 0: the answer was lost
    assert [m.get_msgId() for _, m in asked_anew] == [M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, M.MAVLINK_MSG_ID_COMMAND_ACK]


def test_a_request_overtaken_by_its_retransmission_runs_once(vehicle):
    request = (M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    retransmitted = over_the_wire(M.MAVLink_command_long_message(SYS, 1, request[0], 1, request[1], *[NAN] * 6))
    out = send(vehicle, retransmitted) + send(vehicle, command_long(*request), now_us=30_000)  # the link reordered
    assert len([m for _, m in out if m.get_msgId() == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION]) == 1
    assert [a.result for a in acks(out)] == [M.MAV_RESULT_ACCEPTED] * 2


def test_takeoff_is_answered_once_accepted_at_once_as_px4_does_with_no_in_progress(vehicle):
    """PX4 has no long-running flight command: commander ACKs NAV_TAKEOFF (and DO_REPOSITION) ACCEPTED as it
    switches mode, and the mode tells the progress; so there is no IN_PROGRESS and nothing to COMMAND_CANCEL."""
    send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    out = send(vehicle, command_long(M.MAV_CMD_NAV_TAKEOFF), now_us=100_000)
    assert vehicle.commander.mode == FlightMode.TAKEOFF
    now = 100_000
    for _ in range(1500):  # the 3 s of the climb: every message it sends
        vehicle.step(now := now + 2000)
        out += vehicle.drain_outbox()
    assert [(a.result, a.progress) for a in acks(out)] == [(M.MAV_RESULT_ACCEPTED, 0)]
    assert not hasattr(M, "MAVLINK_MSG_ID_COMMAND_CANCEL")  # not in this common dialect: an unknown id, refused


def test_the_same_command_after_the_state_changed_runs_again(vehicle):
    send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    now = run(vehicle, 0, 10.5)  # COM_DISARM_PRFLT: auto-disarm after 10 s on the ground
    assert not vehicle.commander.armed
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1), now_us=now)).result == 0
    assert vehicle.commander.armed and vehicle.commands.duplicates == 0


def test_set_mode_message_changes_the_mode_without_an_ack(vehicle):
    out = send(vehicle, over_the_wire(M.MAVLink_set_mode_message(SYS, 1, FlightMode.POSCTL.custom_mode)))
    assert acks(out) == [] and vehicle.commander.mode is FlightMode.POSCTL


def test_do_set_mode_maps_px4_main_and_sub_modes(vehicle):
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_DO_SET_MODE, 1, 4, 6))).result == 0
    assert vehicle.commander.mode is FlightMode.LAND
    assert (
        the_ack(send(vehicle, command_long(M.MAV_CMD_DO_SET_MODE, 1, 1, 0))).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    )
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_DO_SET_MODE, 1, 42, 0))).result == M.MAV_RESULT_DENIED
    assert vehicle.commander.mode is FlightMode.LAND


def test_change_speed_outside_the_limit_is_denied(vehicle):
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_DO_CHANGE_SPEED, 1, 50.0, -1, 0))).result == M.MAV_RESULT_DENIED
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_DO_CHANGE_SPEED, 1, 2.0, -1, 0))).result == 0
    assert vehicle.navigator.cruise_mps == 2.0


def test_mission_messages_get_mission_ack_unsupported_without_a_mission_component(vehicle):
    out = send(vehicle, over_the_wire(M.MAVLink_mission_count_message(SYS, 1, 3, 0)))
    (ack,) = [m for _, m in out]
    assert ack.get_msgId() == M.MAVLINK_MSG_ID_MISSION_ACK and ack.type == M.MAV_MISSION_UNSUPPORTED
    assert (ack.target_system, ack.target_component) == (245, 190)


def test_timesync_request_is_answered_with_our_time_in_ns_and_its_ts1_echoed(vehicle):
    out = send(vehicle, over_the_wire(M.MAVLink_timesync_message(0, 987_654_321)), now_us=2_500_000)
    (reply,) = [m for _, m in out]
    assert (reply.get_msgId(), reply.tc1, reply.ts1) == (M.MAVLINK_MSG_ID_TIMESYNC, 2_500_000_000, 987_654_321)
    assert send(vehicle, over_the_wire(M.MAVLink_timesync_message(5, 987_654_321))) == []  # a reply, not a request


def test_ping_is_answered_to_its_sender(vehicle):
    out = send(vehicle, over_the_wire(M.MAVLink_ping_message(123456, 7, 0, 0)))
    (pong,) = [m for _, m in out]
    assert (pong.time_usec, pong.seq, pong.target_system, pong.target_component) == (123456, 7, 245, 190)


class Stream:
    """An offboard source whose readiness the test switches."""

    def __init__(self):
        self.refusal = "no setpoint stream"

    def engage_refusal(self, now_us):
        return self.refusal

    def setpoint(self, state, now_us):
        return None


def test_a_refused_command_sent_again_runs_again(vehicle):
    stream = Stream()
    vehicle.attach_offboard(stream)
    stream.refusal = None
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_DO_SET_MODE, 1, 6, 0))).result == 0
    stream.refusal = "no setpoint stream"
    arm = command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert the_ack(send(vehicle, arm)).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    stream.refusal = None  # the cause is fixed; arming state and mode are as they were
    assert the_ack(send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1), now_us=1000)).result == 0
    assert vehicle.commander.armed and vehicle.commands.duplicates == 0


def test_a_refusals_reason_goes_out_before_its_ack(vehicle):
    stream = Stream()
    vehicle.attach_offboard(stream)
    send(vehicle, command_long(M.MAV_CMD_DO_SET_MODE, 1, 6, 0))
    stream.refusal = "no setpoint stream"
    kinds = [m.get_type() for _, m in send(vehicle, command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1))]
    assert "STATUSTEXT" in kinds and kinds.index("STATUSTEXT") < kinds.index("COMMAND_ACK"), kinds
