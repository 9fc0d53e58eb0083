"""Failure injection through the real Vehicle on a fake clock: MAV_CMD_INJECT_FAILURE's answers, and each
failure's consequence on the estimator, telemetry, HealthInputs and the airframe, on simulated time."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.estimator.estimator import DEAD_RECKON_LIMIT_S
from autopilot.failure.schedule import FailureSchedule, parse_failure
from sim.mavlink import MavBatteryChargeState
from tests.autopilot_process import in_process_vehicle
from tests.protocol.test_commander import Clock, arm_and_take_off, fly, texts
from tests.protocol.test_commands import command_long, send, the_ack
from tests.protocol.test_telemetry import build

pytestmark = pytest.mark.protocol

M = mavlink


def inject(vehicle, clock, unit, kind, instance=0):
    return the_ack(send(vehicle, command_long(M.MAV_CMD_INJECT_FAILURE, unit, kind, instance), clock.now_us)).result


@pytest.fixture
def vehicle():
    v = in_process_vehicle()
    v.store.set("SYS_FAILURE_EN", 1)
    return v


@pytest.fixture
def clock():
    return Clock()


def test_denied_until_sys_failure_en_then_accepted_or_unsupported_with_the_reason(clock):
    vehicle = in_process_vehicle()
    assert inject(vehicle, clock, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_DENIED
    assert "Failure injection disabled: set SYS_FAILURE_EN to 1" in texts(vehicle)
    assert vehicle.vehicle_health.failures.version == 0
    vehicle.store.set("SYS_FAILURE_EN", 1)
    assert inject(vehicle, clock, M.FAILURE_UNIT_SENSOR_MAG, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_UNSUPPORTED
    assert inject(vehicle, clock, M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 6) == M.MAV_RESULT_UNSUPPORTED
    assert texts(vehicle) == ["Failure injection: mag off is not simulated",
                              "Failure injection: no motor 6 (1-4, 0 all)"]
    assert inject(vehicle, clock, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_ACCEPTED
    assert texts(vehicle) == ["Failure injected: GPS off"]
    fly(vehicle, clock, 0.04)
    assert vehicle.health.failed_sensors == ("GPS",)
    sys_status = build(vehicle, M.MAVLINK_MSG_ID_SYS_STATUS)
    assert not sys_status.onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_GPS


def test_gps_off_in_flight_dead_reckons_then_the_position_is_invalid_after_the_px4_timeout(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    assert vehicle.health.horizontal_position_valid
    injected_us = clock.now_us
    assert inject(vehicle, clock, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_ACCEPTED
    fly(vehicle, clock, 1.2)
    assert vehicle.estimation.status().dead_reckoning and vehicle.health.horizontal_position_valid
    assert build(vehicle, M.MAVLINK_MSG_ID_GPS_RAW_INT).fix_type == M.GPS_FIX_TYPE_NO_FIX
    assert fly(vehicle, clock, 10.0, until=lambda v: not v.health.horizontal_position_valid)
    # valid while dead reckoning for EKF2_NOAID_TOUT (5 s) after the last fused sample (which arrived up to
    # a GPS period and its 110 ms delay before the failure), then not
    invalid_after_s = (clock.now_us - injected_us) / 1e6
    assert DEAD_RECKON_LIMIT_S - 0.25 < invalid_after_s < DEAD_RECKON_LIMIT_S + 0.1
    status = vehicle.estimation.status()
    assert not status.flags & M.ESTIMATOR_POS_HORIZ_ABS and status.flags & M.ESTIMATOR_POS_VERT_ABS
    assert vehicle.health.vertical_position_valid
    assert inject(vehicle, clock, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OK) == M.MAV_RESULT_ACCEPTED
    assert fly(vehicle, clock, 3.0, until=lambda v: v.health.horizontal_position_valid)
    assert build(vehicle, M.MAVLINK_MSG_ID_GPS_RAW_INT).fix_type == M.GPS_FIX_TYPE_3D_FIX
    assert vehicle.health.failed_sensors == ()


def test_baro_off_makes_the_height_invalid_after_its_timeout(vehicle, clock):
    arm_and_take_off(vehicle, clock)
    inject(vehicle, clock, M.FAILURE_UNIT_SENSOR_BARO, M.FAILURE_TYPE_OFF)
    fly(vehicle, clock, 0.3)
    assert vehicle.health.vertical_position_valid
    assert fly(vehicle, clock, 0.5, until=lambda v: not v.health.vertical_position_valid)
    sys_status = build(vehicle, M.MAVLINK_MSG_ID_SYS_STATUS)
    assert not sys_status.onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE


def test_a_motor_off_in_flight_the_vehicle_spins_down_falls_crashes_and_disarms(vehicle, clock):
    vehicle.store.set("MIS_TAKEOFF_ALT", 2.5)
    arm_and_take_off(vehicle, clock)
    texts(vehicle)
    injected_us = clock.now_us
    assert inject(vehicle, clock, M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 1) == M.MAV_RESULT_ACCEPTED
    fly(vehicle, clock, 0.2)
    assert vehicle.sim.rotor_output[0] < 0.01 < min(vehicle.sim.rotor_output[1:])
    assert fly(vehicle, clock, 5.0, until=lambda v: v.sim.crash is not None)
    assert 1.0 < (clock.now_us - injected_us) / 1e6 < 4.0  # measured 2.1 s from 2.5 m
    fly(vehicle, clock, 0.1)
    assert not vehicle.commander.armed
    said = texts(vehicle)
    assert said[0] == "Failure injected: motor 1 off" and said[1].startswith("Crash: the vehicle hit the floor at")
    assert said[2] == "Disarmed after a crash"


def test_two_motors_off_on_one_side_it_rolls_over_and_the_failure_detector_trips_before_the_crash(vehicle, clock):
    vehicle.store.set("MIS_TAKEOFF_ALT", 8.0)
    arm_and_take_off(vehicle, clock)
    injected_us = clock.now_us
    for motor in (1, 4):  # front-right and rear-right
        assert inject(vehicle, clock, M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, motor) == M.MAV_RESULT_ACCEPTED
    assert fly(vehicle, clock, 3.0, until=lambda v: v.health.attitude_failure)
    tripped_s = (clock.now_us - injected_us) / 1e6
    assert 0.3 < tripped_s < 2.0  # at least FD_FAIL_R_TTRI beyond 60 degrees (measured 1.5 s)
    assert vehicle.sim.crash is None
    assert any(t.startswith("Failure detector: attitude failure, roll") for t in texts(vehicle))
    assert fly(vehicle, clock, 5.0, until=lambda v: v.sim.crash is not None)


def test_the_mavlink_signal_off_the_vehicle_hears_nothing_but_the_injection_that_restores_it(vehicle, clock):
    assert inject(vehicle, clock, M.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_ACCEPTED
    arm = command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert send(vehicle, arm, clock.now_us) == [] and not vehicle.commander.armed
    assert inject(vehicle, clock, M.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, M.FAILURE_TYPE_OK) == M.MAV_RESULT_ACCEPTED
    assert the_ack(send(vehicle, arm, clock.now_us)).result == M.MAV_RESULT_ACCEPTED


def test_a_scheduled_failure_happens_at_its_simulated_time(vehicle, clock):
    vehicle.vehicle_health.schedule = FailureSchedule([parse_failure("baro:stuck@1.5"), parse_failure("baro:ok@3")])
    assert fly(vehicle, clock, 5.0, until=lambda v: v.health.failed_sensors == ("barometer",))
    assert clock.now_us == pytest.approx(1_500_000, abs=20_000)
    assert fly(vehicle, clock, 5.0, until=lambda v: v.health.failed_sensors == ())
    assert clock.now_us == pytest.approx(3_000_000, abs=20_000)
    assert texts(vehicle) == ["Failure injected: barometer stuck", "Failure cleared: barometer"]


def test_a_fast_drained_battery_warns_low_in_flight_and_reports_it(vehicle, clock):
    vehicle.store.set("SIM_BAT_DRAIN", 30.0)
    arm_and_take_off(vehicle, clock)
    full = build(vehicle, M.MAVLINK_MSG_ID_BATTERY_STATUS)
    assert fly(vehicle, clock, 40.0, until=lambda v: v.health.battery_warning is MavBatteryChargeState.LOW)
    low = build(vehicle, M.MAVLINK_MSG_ID_BATTERY_STATUS)
    assert low.charge_state == M.MAV_BATTERY_CHARGE_STATE_LOW and low.battery_remaining == 15
    assert low.voltages[0] < full.voltages[0] - 300 and low.current_consumed > full.current_consumed
    assert math.isclose(vehicle.health.battery_remaining_frac, 0.15, abs_tol=0.005)
    assert "Low battery level! Return advised" in texts(vehicle)
    sys_status = build(vehicle, M.MAVLINK_MSG_ID_SYS_STATUS)
    assert sys_status.battery_remaining == 15 and sys_status.voltage_battery == low.voltages[0]
    assert not sys_status.onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_BATTERY
