"""The ground station's command sender and parameter setter under a fake clock: retries, IN_PROGRESS,
refusals with the vehicle's reason, timeouts, and replies from other systems ignored."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs.link.command_sender import IN_PROGRESS_TIMEOUT_US, RETRIES, TIMEOUT_US, command_int, command_long
from gcs.link.exchange import RetryTimer, Target
from gcs.link.param_setter import ParamSetter

pytestmark = pytest.mark.protocol

VEHICLE = (3, 1)
GCS = (255, 190)
TARGET = Target(*VEHICLE, own_sysid=GCS[0], own_compid=GCS[1])


def wire(message: mavlink.MAVLink_message, source: tuple[int, int] = VEHICLE) -> mavlink.MAVLink_message:
    """The message as the ground station receives it: packed with the sender's ids and parsed back."""
    packed = message.pack(mavlink.MAVLink(None, srcSystem=source[0], srcComponent=source[1]))
    return mavlink.MAVLink(None).parse_buffer(packed)[0]


def ack(command: int, result: int, target: tuple[int, int] = GCS) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_command_ack_message(command, result, 0, 0, *target)


ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM


def test_a_command_is_sent_once_and_succeeds_on_its_ack() -> None:
    sender = command_long(TARGET, ARM, 1, what="arming")
    (sent,) = sender.tick(0)
    assert (sent.get_type(), sent.command, sent.confirmation, sent.param1) == ("COMMAND_LONG", ARM, 0, 1.0)
    assert math.isnan(sent.param7) and (sent.target_system, sent.target_component) == VEHICLE
    assert sender.tick(TIMEOUT_US - 1) == []
    sender.on_message(wire(ack(ARM, mavlink.MAV_RESULT_ACCEPTED)), 100_000)
    assert sender.done and sender.succeeded and sender.result == mavlink.MAV_RESULT_ACCEPTED
    assert sender.tick(10 * TIMEOUT_US) == []


def test_an_unanswered_command_is_retried_with_rising_confirmation_then_fails() -> None:
    sender = command_long(TARGET, ARM, 1, what="arming")
    confirmations = [m.confirmation for m in sender.tick(0)]
    now_us = 0
    while not sender.done:
        now_us += 10_000
        confirmations += [m.confirmation for m in sender.tick(now_us)]
    assert confirmations == list(range(RETRIES + 1))
    assert now_us == (RETRIES + 1) * TIMEOUT_US  # each try waited its full timeout of the given clock
    assert not sender.succeeded and sender.error == f"arming: no COMMAND_ACK after {RETRIES + 1} tries"


def test_in_progress_stops_the_retries_until_the_final_ack() -> None:
    sender = command_long(TARGET, mavlink.MAV_CMD_NAV_TAKEOFF, what="take-off")
    sender.tick(0)
    sender.on_message(wire(ack(mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_RESULT_IN_PROGRESS)), 200_000)
    assert not sender.done
    assert sender.tick(200_000 + IN_PROGRESS_TIMEOUT_US - 1) == []  # no retry while the vehicle works on it
    sender.on_message(wire(ack(mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_RESULT_ACCEPTED)), 2_000_000)
    assert sender.succeeded


def test_a_refusal_fails_at_once_with_the_vehicles_reason() -> None:
    sender = command_long(TARGET, ARM, 1, what="arming")
    sender.tick(0)
    text = mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_CRITICAL, b"Preflight Fail: no home")
    sender.on_message(wire(text), 50_000)
    sender.on_message(wire(ack(ARM, mavlink.MAV_RESULT_DENIED)), 60_000)
    assert sender.done and not sender.succeeded and sender.result == mavlink.MAV_RESULT_DENIED
    assert sender.error == "arming refused (MAV_RESULT_DENIED): Preflight Fail: no home"


def test_acks_for_another_command_system_or_ground_station_are_ignored() -> None:
    sender = command_long(TARGET, ARM, 1, what="arming")
    sender.tick(0)
    sender.on_message(wire(ack(mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_RESULT_DENIED)), 1)
    sender.on_message(wire(ack(ARM, mavlink.MAV_RESULT_DENIED), source=(7, 1)), 2)  # another vehicle
    sender.on_message(wire(ack(ARM, mavlink.MAV_RESULT_DENIED, target=(246, 190))), 3)  # for another GCS
    assert not sender.done
    sender.on_message(wire(ack(ARM, mavlink.MAV_RESULT_ACCEPTED, target=(0, 0))), 4)  # to everyone
    assert sender.succeeded


def test_command_int_carries_the_position_as_integers_and_retries_it_unchanged() -> None:
    sender = command_int(TARGET, mavlink.MAV_CMD_DO_REPOSITION, mavlink.MAV_FRAME_GLOBAL, (1.0, 0.0, 0.0, math.nan),
                         47.3977421, 8.5455941, 490.5, what="moving")
    (first,) = sender.tick(0)
    (again,) = sender.tick(TIMEOUT_US)
    assert (first.x, first.y, first.z) == (again.x, again.y, again.z) == (473977421, 85455941, 490.5)


def test_a_parameter_set_succeeds_on_its_echo_and_ignores_other_parameters() -> None:
    setter = ParamSetter(TARGET, "MIS_TAKEOFF_ALT", 1.25)
    (sent,) = setter.tick(0)
    assert (sent.get_type(), sent.param_id, sent.param_value) == ("PARAM_SET", "MIS_TAKEOFF_ALT", 1.25)
    setter.on_message(wire(mavlink.MAVLink_param_value_message(b"MPC_XY_P", 0.95, 9, 100, 3)), 10_000)
    assert not setter.done
    setter.on_message(wire(mavlink.MAVLink_param_value_message(b"MIS_TAKEOFF_ALT", 1.25, 9, 100, 4)), 20_000)
    assert setter.succeeded and setter.kept == 1.25


def test_a_parameter_the_vehicle_kept_is_a_refusal_and_silence_a_timeout() -> None:
    setter = ParamSetter(TARGET, "MIS_TAKEOFF_ALT", 1000.0)
    setter.tick(0)
    setter.on_message(wire(mavlink.MAVLink_param_value_message(b"MIS_TAKEOFF_ALT", 2.5, 9, 100, 4)), 20_000)
    assert setter.error == "parameter MIS_TAKEOFF_ALT=1000 refused; the vehicle kept 2.5"
    silent = ParamSetter(TARGET, "MIS_TAKEOFF_ALT", 1.0, timeout_us=100_000, retries=2)
    sends = len(silent.tick(0))
    for now_us in range(0, 1_000_000, 10_000):
        sends += len(silent.tick(now_us))
    assert sends == 3 and silent.error == "parameter MIS_TAKEOFF_ALT: no PARAM_VALUE after 3 tries"


def test_the_retry_timer_counts_retries_and_restarts_on_progress() -> None:
    timer = RetryTimer(timeout_us=100, retries=1)
    timer.progress(0)
    assert not timer.due(99) and timer.due(100) and not timer.exhausted
    assert not timer.due(199) and timer.due(200) and timer.exhausted
    timer.progress(250, timeout_us=1000)
    assert not timer.exhausted and not timer.due(1249) and timer.due(1250)
