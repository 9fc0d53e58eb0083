"""Failure injection's pure parts: which injections are served (PX4's answers), `--fail` parsing, the schedule,
each sensor fault's effect on the sample stream, and the failure detector's timing on simulated time."""

import math

import numpy as np
import pytest

from autopilot.failure.detector import FailureDetector
from autopilot.failure.injection import Failures
from autopilot.failure.schedule import FailureSchedule, parse_failure
from autopilot.params import ParamStore
from sim.errors import UserError
from sim.frames import quat_from_euler
from sim.mavlink import FailureType, FailureUnit, MavResult
from sim.sensors import Fault, SensorSuite
from tests.unit.test_sensors import DT_US, flying_truth

pytestmark = pytest.mark.unit

U, T = FailureUnit, FailureType


@pytest.mark.parametrize("unit, kind", [
    (U.SENSOR_GPS, T.OFF), (U.SENSOR_GPS, T.STUCK), (U.SENSOR_GPS, T.WRONG), (U.SENSOR_BARO, T.OFF),
    (U.SENSOR_BARO, T.STUCK), (U.SENSOR_ACCEL, T.OFF), (U.SENSOR_ACCEL, T.STUCK), (U.SENSOR_GYRO, T.OFF),
    (U.SENSOR_GYRO, T.STUCK), (U.SYSTEM_MOTOR, T.OFF), (U.SYSTEM_BATTERY, T.OFF), (U.SYSTEM_BATTERY, T.WRONG),
    (U.SYSTEM_MAVLINK_SIGNAL, T.OFF),
])
def test_each_simulated_failure_is_accepted_and_ok_restores_it(unit, kind):
    failures = Failures()
    assert failures.inject(unit, kind, 0).result == MavResult.ACCEPTED
    assert failures.type_of(unit) is kind or failures.motors_off
    assert failures.inject(unit, T.OK, 0).result == MavResult.ACCEPTED
    assert failures.type_of(unit) is T.OK and not failures.motors_off and failures.version == 2


@pytest.mark.parametrize("unit, kind, instance, reason", [
    (U.SENSOR_MAG, T.OFF, 0, "mag off is not simulated"),
    (U.SENSOR_BARO, T.WRONG, 0, "barometer wrong is not simulated"),
    (U.SENSOR_GPS, T.SLOW, 0, "GPS slow is not simulated"),
    (U.SYSTEM_RC_SIGNAL, T.OFF, 0, "rc_signal off is not simulated"),
    (U.SYSTEM_MOTOR, T.STUCK, 1, "motor stuck is not simulated"),
    (U.SYSTEM_MOTOR, T.OFF, 5, "no motor 5 (1-4, 0 all)"),
    (U.SENSOR_GPS, T.OFF, 2, "no GPS 2 (the vehicle has one"),
    (77, T.OFF, 0, "unit 77, type 1 unknown"),
    (U.SENSOR_GPS, 42, 0, "unit 4, type 42 unknown"),
])
def test_what_is_not_simulated_is_unsupported_with_the_reason_and_changes_nothing(unit, kind, instance, reason):
    failures = Failures()
    decision = failures.inject(unit, kind, instance)
    assert decision.result == MavResult.UNSUPPORTED and reason in (decision.reason or "")
    assert failures.version == 0 and not failures.failed_sensors and not failures.motors_off


def test_motors_by_instance_one_based_zero_all_and_failed_sensors_by_name():
    failures = Failures()
    failures.inject(U.SYSTEM_MOTOR, T.OFF, 1)
    failures.inject(U.SYSTEM_MOTOR, T.OFF, 3)
    assert failures.motors_off == {0, 2}
    failures.inject(U.SYSTEM_MOTOR, T.OK, 1)
    assert failures.motors_off == {2}
    failures.inject(U.SYSTEM_MOTOR, T.OFF, 0)
    assert failures.motors_off == {0, 1, 2, 3}
    failures.inject(U.SENSOR_GPS, T.OFF, 1)
    failures.inject(U.SENSOR_BARO, T.STUCK, 0)
    assert failures.failed_sensors == ("barometer", "GPS")
    assert failures.sensor_fault("gps") is Fault.OFF and failures.sensor_fault("baro") is Fault.STUCK
    assert not failures.link_silenced


def test_fail_flags_parse_into_the_injections_and_fall_due_in_time_order():
    specs = [parse_failure("gps:off@30"), parse_failure("Motor:OFF:2@12.5"), parse_failure("gps:ok@45"),
             parse_failure("mavlink:off@0")]
    assert (specs[1].unit, specs[1].kind, specs[1].instance, specs[1].at_us) == (U.SYSTEM_MOTOR, T.OFF, 2, 12_500_000)
    assert specs[0].describe() == "GPS off at 30 s"
    schedule = FailureSchedule(specs)
    assert [s.at_us for s in schedule.due(12_499_999)] == [0]
    assert [s.at_us for s in schedule.due(30_000_000)] == [12_500_000, 30_000_000]
    assert schedule.due(44_000_000) == [] and len(schedule.pending) == 1


@pytest.mark.parametrize("text, says", [
    ("gps:off", "expected UNIT:TYPE[:INSTANCE]@SECONDS"),
    ("gps@30", "expected UNIT:TYPE"),
    ("gps:off:1:2@30", "expected UNIT:TYPE"),
    ("sonar:off@30", "unknown unit 'sonar' (use gyro, accel, baro, gps, motor, battery, mavlink)"),
    ("gps:of@30", "unknown type 'of' (use ok, off, stuck, wrong)"),
    ("baro:wrong@30", "barometer wrong is not simulated"),
    ("motor:off:9@30", "no motor 9"),
    ("motor:off:x@30", "instance 'x' must be a whole number"),
    ("gps:off@soon", "the time 'soon' must be simulated seconds >= 0"),
    ("gps:off@-1", "must be simulated seconds >= 0"),
    ("gps:off@nan", "must be simulated seconds >= 0"),
])
def test_a_bad_fail_flag_is_one_clear_line(text, says):
    with pytest.raises(UserError) as error:
        parse_failure(text)
    message = str(error.value)
    assert message.startswith(f"--fail {text!r}: ") and says in message and "\n" not in message


def suite_on_a_flight(seconds=3.0):
    vehicle, truths = flying_truth(int(seconds * 500))
    return SensorSuite(vehicle.sensors, vehicle.gravity_mps2, np.random.default_rng(1), 1.0), truths


def stream(suite, truths, attribute):
    """(time_us, sample or None) of one sensor for each step, the IMU's from update()'s return."""
    out = []
    for truth in truths:
        imu = suite.update(truth)
        out.append((truth.time_us, imu if attribute == "imu" else getattr(suite, attribute)))
    return out


def test_gps_off_delivers_nothing_and_ok_brings_it_back():
    suite, truths = suite_on_a_flight()
    half = len(truths) // 2
    before = [s for _, s in stream(suite, truths[:half], "gps") if s is not None]
    suite.set_fault("gps", Fault.OFF)
    during = [s for _, s in stream(suite, truths[half:half + 250], "gps") if s is not None]
    suite.set_fault("gps", Fault.OK)
    after = [s for _, s in stream(suite, truths[half + 250:], "gps") if s is not None]
    assert len(before) >= 7 and during == [] and len(after) >= 3


def test_a_stuck_gps_and_baro_repeat_their_last_sample_at_each_new_time():
    suite, truths = suite_on_a_flight()
    half = len(truths) // 2
    last_gps = last_baro = None
    for truth in truths[:half]:
        suite.update(truth)
        last_gps, last_baro = suite.gps or last_gps, suite.baro or last_baro
    assert last_gps is not None and last_baro is not None
    suite.set_fault("gps", Fault.STUCK)
    suite.set_fault("baro", Fault.STUCK)
    stuck, baro = [], []
    for truth in truths[half:]:
        suite.update(truth)
        stuck += [suite.gps] if suite.gps else []
        baro += [suite.baro] if suite.baro else []
    assert len(stuck) >= 5 and all(s.pos_ned_m == last_gps.pos_ned_m and s.vel_ned_mps == last_gps.vel_ned_mps
                                   for s in stuck)
    assert len({s.time_us for s in stuck}) == len(stuck) and stuck[0].time_us > last_gps.time_us
    assert len(baro) >= 8 and {s.height_m for s in baro} == {last_baro.height_m}
    assert baro[-1].time_us > baro[0].time_us > last_baro.time_us


def test_a_wrong_gps_is_offset_by_px4s_degree_and_100_m():
    suite, truths = suite_on_a_flight(1.0)
    suite.set_fault("gps", Fault.WRONG)
    rows = [(t, s) for t, s in stream(suite, truths, "gps") if s is not None]
    truth_at = {t.time_us: t for t in truths}
    for _, sample in rows:
        truth = truth_at[sample.time_us]
        assert sample.pos_ned_m[0] - truth.pos_ned_m[0] == pytest.approx(111_195.0, abs=2.0)
        assert sample.pos_ned_m[2] - truth.pos_ned_m[2] == pytest.approx(-100.0, abs=3.0)
        assert sample.vel_ned_mps[1] - truth.vel_ned_mps[1] == pytest.approx(-8.0, abs=0.5)
    assert rows
    with pytest.raises(ValueError, match="no wrong fault for sensor 'baro'"):
        suite.set_fault("baro", Fault.WRONG)


def test_an_imu_with_its_accelerometer_off_gives_the_estimator_nothing_a_stuck_gyro_its_last_rate():
    suite, truths = suite_on_a_flight(2.0)
    assert [s for _, s in stream(suite, truths[:500], "imu") if s is not None]
    suite.set_fault("accel", Fault.OFF)
    assert [s for _, s in stream(suite, truths[500:600], "imu") if s is not None] == []
    suite.set_fault("accel", Fault.OK)
    suite.set_fault("gyro", Fault.STUCK)
    held = [s for _, s in stream(suite, truths[600:], "imu") if s is not None]
    assert len(held) > 50 and len({s.gyro_frd_radps for s in held}) == 1
    assert len({s.accel_frd_mps2 for s in held}) == len(held)  # the accelerometer still reads
    rate = suite.rate_gyro(truths[-2], DT_US * 1e-6)
    assert suite.rate_gyro(truths[-1], DT_US * 1e-6) == rate


def tilted(roll_deg=0.0, pitch_deg=0.0):
    return quat_from_euler(math.radians(roll_deg), math.radians(pitch_deg), 0.3)


def run_detector(detector, attitude, armed, start_us, seconds, step_us=20_000):
    """(time_us, attitude_failure) at each commander tick; the events raised."""
    rows, events = [], []
    for i in range(int(seconds * 1e6 / step_us)):
        now_us = start_us + i * step_us
        event = detector.update(attitude, armed, now_us)
        events += [event] if event else []
        rows.append((now_us, detector.attitude_failure))
    return rows, events


def test_the_failure_detector_trips_after_fd_fail_r_ttri_and_clears_at_once():
    store = ParamStore.default()
    detector = FailureDetector(store)
    assert run_detector(detector, tilted(roll_deg=59.0), True, 0, 2.0)[0][-1] == (1_980_000, False)
    rows, events = run_detector(detector, tilted(roll_deg=-70.0), True, 2_000_000, 1.0)
    first = next(t for t, failed in rows if failed)
    assert first - 2_000_000 == 300_000  # FD_FAIL_R_TTRI 0.3 s, PX4's default
    assert [e.text for e in events] == ["Failure detector: attitude failure, roll 70 deg beyond FD_FAIL_R 60"]
    assert run_detector(detector, tilted(), True, 3_000_000, 0.02)[0] == [(3_000_000, False)]


def test_the_pitch_limit_has_its_own_time_and_zero_turns_an_axis_off():
    store = ParamStore.default()
    store.set_many({"FD_FAIL_P": 45.0, "FD_FAIL_P_TTRI": 1.0, "FD_FAIL_R": 0.0})
    detector = FailureDetector(store)
    rows, events = run_detector(detector, tilted(pitch_deg=50.0), True, 0, 2.0)
    assert next(t for t, failed in rows if failed) == 1_000_000 and "pitch 50 deg beyond FD_FAIL_P 45" in events[0].text
    assert not any(f for _, f in run_detector(FailureDetector(store), tilted(roll_deg=170.0), True, 0, 2.0)[0])


def test_the_failure_detector_does_nothing_while_disarmed_and_a_disarm_resets_it():
    detector = FailureDetector(ParamStore.default())
    assert not any(f for _, f in run_detector(detector, tilted(roll_deg=90.0), False, 0, 2.0)[0])
    run_detector(detector, tilted(roll_deg=90.0), True, 0, 0.2)
    run_detector(detector, tilted(roll_deg=90.0), False, 200_000, 0.02)
    rows, _ = run_detector(detector, tilted(roll_deg=90.0), True, 220_000, 0.4)
    assert next(t for t, failed in rows if failed) == 520_000
