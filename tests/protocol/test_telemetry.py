"""Telemetry on simulated time: stream schedules, SYS_STATUS health bits, message fields, STATUSTEXT chunks."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.telemetry.health import sensor_bits
from autopilot.telemetry.messages import BUILDERS, statustext
from autopilot.telemetry.service import STREAMABLE_IDS
from autopilot.telemetry.streams import GCS_RATES_HZ, ONBOARD_RATES_HZ, StreamSchedule
from sim.mavlink import FailureType, FlightMode
from sim.quadrotor import PHYSICS_DT_US
from tests.autopilot_process import in_process_vehicle

pytestmark = pytest.mark.protocol

M = mavlink
STEP_US = 2000


def count_over(schedule, seconds, start_us=0):
    counts = {}
    for now in range(start_us, start_us + int(seconds * 1e6), STEP_US):
        for msg_id in schedule.due(now):
            counts[msg_id] = counts.get(msg_id, 0) + 1
    return counts


@pytest.mark.parametrize("rates", [GCS_RATES_HZ, ONBOARD_RATES_HZ], ids=["gcs", "onboard"])
def test_every_stream_keeps_its_rate_on_physics_step_boundaries(rates):
    counts = count_over(StreamSchedule(rates, STREAMABLE_IDS), 30.0)
    for msg_id, hz in rates.items():
        assert counts[msg_id] == pytest.approx(30.0 * hz, abs=1), M.mavlink_map[msg_id].msgname


def test_set_interval_stops_restores_and_changes_a_stream():
    schedule = StreamSchedule(GCS_RATES_HZ, STREAMABLE_IDS)
    assert schedule.set_interval(M.MAVLINK_MSG_ID_ATTITUDE, -1, 0)
    assert M.MAVLINK_MSG_ID_ATTITUDE not in count_over(schedule, 1.0)
    assert schedule.interval_us(M.MAVLINK_MSG_ID_ATTITUDE) == -1
    assert schedule.set_interval(M.MAVLINK_MSG_ID_HIGHRES_IMU, 40_000, 1_000_000)
    assert count_over(schedule, 2.0, 1_000_000)[M.MAVLINK_MSG_ID_HIGHRES_IMU] == 50
    assert schedule.set_interval(M.MAVLINK_MSG_ID_ATTITUDE, 0, 3_000_000)
    assert schedule.interval_us(M.MAVLINK_MSG_ID_ATTITUDE) == 20_000
    assert not schedule.set_interval(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 100_000, 0)
    assert schedule.interval_us(12345) == 0  # not available


def test_health_bits_make_every_mavsdk_health_item_true():
    present, enabled, health = sensor_bits(prearm_ok=True, battery_ok=True)
    needed = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL | M.MAV_SYS_STATUS_SENSOR_3D_MAG
              | M.MAV_SYS_STATUS_SENSOR_GPS | M.MAV_SYS_STATUS_PREARM_CHECK)
    assert present & needed == enabled & needed == health & needed == needed
    assert not present & M.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
    # No fence: MAVProxy would otherwise report "fence present, enabled".
    assert not (present | enabled | health) & M.MAV_SYS_STATUS_GEOFENCE
    assert not sensor_bits(prearm_ok=False, battery_ok=True)[2] & M.MAV_SYS_STATUS_PREARM_CHECK


@pytest.fixture
def vehicle():
    return in_process_vehicle(instance=4)


def build(vehicle, msg_id):
    return BUILDERS[msg_id](vehicle._snapshot())


def test_heartbeat_reports_px4_quadrotor_mode_and_arming(vehicle):
    hb = build(vehicle, M.MAVLINK_MSG_ID_HEARTBEAT)
    assert (hb.type, hb.autopilot, hb.custom_mode, hb.system_status) == (
        M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4, FlightMode.LOITER.custom_mode, M.MAV_STATE_STANDBY)
    assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    vehicle.commander.arm(True, 0)
    hb = build(vehicle, M.MAVLINK_MSG_ID_HEARTBEAT)
    assert hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED and hb.system_status == M.MAV_STATE_ACTIVE


def test_prearm_bit_follows_the_commander(vehicle):
    assert build(vehicle, M.MAVLINK_MSG_ID_SYS_STATUS).onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK
    vehicle.commander.mode = FlightMode.RTL
    assert (
        not build(vehicle, M.MAVLINK_MSG_ID_SYS_STATUS).onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK
    )


def test_positions_are_consistent_between_local_global_and_home(vehicle):
    local = build(vehicle, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED)
    glob = build(vehicle, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT)
    home = build(vehicle, M.MAVLINK_MSG_ID_HOME_POSITION)
    n, e, d = vehicle.sim.state.pos_ned_m
    assert (local.x, local.y, local.z) == pytest.approx((n, e, d), abs=1e-6)
    lat, lon, alt = vehicle.origin.to_global(n, e, d)
    assert (glob.lat, glob.lon, glob.alt) == (round(lat * 1e7), round(lon * 1e7), int(alt * 1000))
    assert glob.relative_alt == 0 and (home.latitude, home.longitude) == (glob.lat, glob.lon)
    assert (home.x, home.y, home.z) == pytest.approx((n, e, d))


def step_for(vehicle, seconds, now_us=0):
    for _ in range(round(seconds * 1e6 / PHYSICS_DT_US)):
        vehicle.step(now_us)
        now_us += PHYSICS_DT_US
    return now_us


def test_gps_raw_int_before_the_first_fix_reports_none(vehicle):
    gps = build(vehicle, M.MAVLINK_MSG_ID_GPS_RAW_INT)
    assert gps.fix_type == M.GPS_FIX_TYPE_NO_FIX and gps.satellites_visible == 0
    assert not build(vehicle, M.MAVLINK_MSG_ID_SYS_STATUS).onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_GPS


def test_gps_raw_int_carries_the_receivers_noisy_fix_and_accuracies():
    vehicle = in_process_vehicle(instance=4, sensor_noise=1.0)
    now_us = step_for(vehicle, 0.2)
    spec = vehicle.sim.params.sensors.gps
    positions = set()
    for _ in range(10):
        gps = build(vehicle, M.MAVLINK_MSG_ID_GPS_RAW_INT)
        assert gps.fix_type == M.GPS_FIX_TYPE_3D_FIX and gps.satellites_visible == spec.satellites
        assert (gps.h_acc, gps.v_acc) == (round(spec.horizontal_noise_m * 1000), round(spec.vertical_noise_m * 1000))
        positions.add((gps.lat, gps.lon, gps.alt))
        now_us = step_for(vehicle, 0.1, now_us)
    assert len(positions) == 10  # a new noisy position every sample, though the vehicle stands still
    health = build(vehicle, M.MAVLINK_MSG_ID_SYS_STATUS).onboard_control_sensors_health
    assert health & M.MAV_SYS_STATUS_SENSOR_GPS and health & M.MAV_SYS_STATUS_AHRS


def test_estimator_status_reports_a_valid_position_and_its_accuracy():
    vehicle = in_process_vehicle(instance=4, sensor_noise=1.0)
    step_for(vehicle, 2.0)
    status = build(vehicle, M.MAVLINK_MSG_ID_ESTIMATOR_STATUS)
    needed = (M.ESTIMATOR_ATTITUDE | M.ESTIMATOR_VELOCITY_HORIZ | M.ESTIMATOR_POS_HORIZ_ABS
              | M.ESTIMATOR_POS_VERT_ABS)
    assert status.flags & needed == needed
    assert 0.0 < status.pos_horiz_accuracy < 0.5 and 0.0 < status.pos_vert_accuracy < 1.0
    assert 0.0 <= status.pos_horiz_ratio < 1.0


def test_losing_gps_clears_its_health_bit_and_then_the_position():
    vehicle = in_process_vehicle(instance=4, sensor_noise=1.0)
    now_us = step_for(vehicle, 1.0)
    vehicle.estimation.sensors.receiver.enabled = False
    step_for(vehicle, 7.0, now_us)
    health = build(vehicle, M.MAVLINK_MSG_ID_SYS_STATUS).onboard_control_sensors_health
    assert not health & M.MAV_SYS_STATUS_SENSOR_GPS
    assert not health & M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    assert not build(vehicle, M.MAVLINK_MSG_ID_ESTIMATOR_STATUS).flags & M.ESTIMATOR_POS_HORIZ_ABS


def test_system_time_is_unix_time_on_the_simulated_clock_and_zero_while_unknown(vehicle):
    assert build(vehicle, M.MAVLINK_MSG_ID_SYSTEM_TIME).time_unix_usec == 0  # nobody set the epoch: unknown
    vehicle.epoch_unix_us = 1_765_000_000_000_000
    st = build(vehicle, M.MAVLINK_MSG_ID_SYSTEM_TIME)
    assert st.time_unix_usec == vehicle.epoch_unix_us + vehicle.sim.time_us
    assert st.time_boot_ms == vehicle.sim.time_us // 1000
    assert GCS_RATES_HZ[M.MAVLINK_MSG_ID_SYSTEM_TIME] == ONBOARD_RATES_HZ[M.MAVLINK_MSG_ID_SYSTEM_TIME] == 1.0


def test_landed_state_and_imu_at_rest(vehicle):
    assert build(vehicle, M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE).landed_state == M.MAV_LANDED_STATE_ON_GROUND
    imu = build(vehicle, M.MAVLINK_MSG_ID_HIGHRES_IMU)
    assert (imu.xacc, imu.yacc, imu.zacc) == pytest.approx((0.0, 0.0, -9.80665), abs=1e-6)


def test_battery_drains_when_the_rotors_turn(vehicle):
    full = build(vehicle, M.MAVLINK_MSG_ID_BATTERY_STATUS)
    hover = (vehicle.sim.params.hover_cmd,) * 4
    for _ in range(3000):  # one minute at hover, at the commander's 50 Hz
        vehicle.vehicle_health.battery.update(hover, 0.02, FailureType.OK, 0)
    later = build(vehicle, M.MAVLINK_MSG_ID_BATTERY_STATUS)
    # the tello's 1S 1.1 Ah pack at about 5.1 A: 85 mAh a minute, 8 % of it
    assert full.battery_remaining == 100 and later.battery_remaining == 92
    assert later.voltages[0] < full.voltages[0] and later.voltages[1] == 65535
    assert later.current_consumed == pytest.approx(5.11 * 60 / 3.6, rel=0.01)
    assert later.current_battery == pytest.approx(511, abs=2) and later.charge_state == M.MAV_BATTERY_CHARGE_STATE_OK


def test_long_statustext_is_split_into_chunks_that_rebuild_the_text():
    text = "x" * 120
    chunks = statustext(M.MAV_SEVERITY_INFO, text)
    assert [c.chunk_seq for c in chunks] == [0, 1, 2] and len({c.id for c in chunks}) == 1 and chunks[0].id != 0
    assert "".join(c.text for c in chunks) == text
    (short,) = statustext(M.MAV_SEVERITY_INFO, "Armed")
    assert short.id == 0


def test_the_vehicle_sends_each_stream_on_its_link_at_its_rate(vehicle):
    counts = [{}, {}]
    for now in range(0, 10_000_000, STEP_US):
        vehicle.step(now)
        for link, msg in vehicle.drain_outbox():
            counts[link][msg.get_msgId()] = counts[link].get(msg.get_msgId(), 0) + 1
    for link, rates in enumerate((GCS_RATES_HZ, ONBOARD_RATES_HZ)):
        for msg_id, hz in rates.items():
            if msg_id == mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS:  # only while orbiting, as PX4
                assert msg_id not in counts[link]
                continue
            assert counts[link][msg_id] == pytest.approx(10 * hz, abs=1)
    assert math.isfinite(vehicle.sim.state.pos_ned_m[2])
