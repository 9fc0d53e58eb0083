"""Sensors: noise off is the truth bit for bit; noise on has the preset's statistics; GPS rate, delay, outage."""

import math
import pathlib

import numpy as np
import pytest

from sim.errors import UserError
from sim.frames import quat_from_euler, quat_rotate, quat_to_euler
from sim.quadrotor import PHYSICS_RATE_HZ, QuadrotorSim, load_vehicle
from sim.quadrotor.simulator import QuadState
from sim.sensors import FIX_TYPE_3D, IMU_RATE_HZ, SensorSuite

pytestmark = pytest.mark.unit

DT_S = 1.0 / PHYSICS_RATE_HZ
DT_US = round(DT_S * 1e6)


def flying_truth(steps: int, preset: str = "tello"):
    """A scripted flight's true states, one per physics step."""
    vehicle = load_vehicle(preset)
    sim = QuadrotorSim(vehicle, None, (0.0, 0.0, -5.0))
    u = vehicle.hover_cmd
    out = []
    for i in range(steps):
        t = i * DT_S
        sim.step((u * (1.02 + 0.02 * math.sin(3 * t)), u * (1.0 + 0.02 * math.cos(2 * t)),
                  u * (1.01 - 0.02 * math.sin(5 * t)), u), DT_S)
        out.append(sim.state)
    return vehicle, out


def record(preset: str, seed: int, noise_scale: float, steps: int = 1500):
    vehicle, truths = flying_truth(steps, preset)
    suite = SensorSuite(vehicle.sensors, vehicle.gravity_mps2, np.random.default_rng(seed), noise_scale)
    rows = []
    for truth in truths:
        imu = suite.update(truth)
        rows.append((truth, imu, suite.baro, suite.heading, suite.gps))
    return vehicle, rows


@pytest.mark.parametrize("preset", ["tello", "x500"])
def test_noise_off_gives_the_truth_bit_for_bit(preset):
    vehicle, rows = record(preset, 1, 0.0)
    g = vehicle.gravity_mps2
    gps_seen = 0
    imu_seen = 0
    for truth, imu, baro, heading, gps in rows:
        if imu is not None:
            imu_seen += 1
            assert imu.time_us == truth.time_us and imu.gyro_frd_radps == truth.rate_frd_radps
            # The specific force rotated back to NED plus gravity is the true acceleration.
            f_ned = quat_rotate(truth.q_wxyz, imu.accel_frd_mps2)
            assert (f_ned[0], f_ned[1], f_ned[2] + g) == pytest.approx(truth.acc_ned_mps2, abs=1e-9)
        if baro is not None:
            assert baro.height_m == -truth.pos_ned_m[2] and baro.time_us == truth.time_us
        if heading is not None:
            assert heading.yaw_rad == quat_to_euler(truth.q_wxyz)[2]
        if gps is not None:
            gps_seen += 1
            measured = next(r[0] for r in rows if r[0].time_us == gps.time_us)
            assert gps.pos_ned_m == measured.pos_ned_m and gps.vel_ned_mps == measured.vel_ned_mps
            assert gps.eph_m == gps.epv_m == 0.0 and gps.fix_type == FIX_TYPE_3D
    assert gps_seen >= 25 and imu_seen == pytest.approx(len(rows) * IMU_RATE_HZ / PHYSICS_RATE_HZ, abs=1)


def test_noise_off_is_the_same_for_every_seed():
    a, b = record("tello", 1, 0.0, 500)[1], record("tello", 99, 0.0, 500)[1]
    assert a == b


def test_the_same_seed_gives_the_same_samples_and_another_seed_others():
    a, b, c = record("tello", 5, 1.0, 500)[1], record("tello", 5, 1.0, 500)[1], record("tello", 6, 1.0, 500)[1]
    assert a == b
    assert a != c


def test_a_vehicle_at_rest_reads_minus_g_on_its_z_axis():
    vehicle = load_vehicle("tello")
    suite = SensorSuite(vehicle.sensors, vehicle.gravity_mps2, np.random.default_rng(0), 0.0)
    q = quat_from_euler(0.0, 0.0, 1.0)
    imu = suite.update(QuadState(0, (0.0, 0.0, 0.0), (0.0,) * 3, (0.0,) * 3, q, (0.0,) * 3, (0.0,) * 4))
    assert imu.accel_frd_mps2 == pytest.approx((0.0, 0.0, -9.81), abs=1e-12)


@pytest.mark.parametrize("preset", ["tello", "x500"])
def test_noise_has_the_preset_figures(preset):
    vehicle = load_vehicle(preset)
    spec = vehicle.sensors
    suite = SensorSuite(spec, vehicle.gravity_mps2, np.random.default_rng(3), 1.0)
    hover = QuadState(0, (0.0, 0.0, -2.0), (0.0,) * 3, (0.0,) * 3, (1.0, 0.0, 0.0, 0.0), (0.0,) * 3, (0.5,) * 4)
    gyro, gps, baro = [], [], []
    for i in range(20_000):
        state = QuadState(i * DT_US, *[getattr(hover, f) for f in ("pos_ned_m", "vel_ned_mps", "acc_ned_mps2",
                                                                     "q_wxyz", "rate_frd_radps", "rotor_cmd")])
        imu = suite.update(state)
        if imu is not None:
            gyro.append(imu.gyro_frd_radps)
        if suite.gps is not None:
            gps.append(suite.gps.pos_ned_m + suite.gps.vel_ned_mps)
        if suite.baro is not None:
            baro.append(suite.baro.height_m)
    gyro_a, gps_a = np.array(gyro), np.array(gps)
    # White noise about a slowly walking bias: the step-to-step differences have variance 2 sigma^2.
    expected = spec.imu.gyro_noise_density_radps_rthz / math.sqrt(suite.imu_dt_s)
    assert np.diff(gyro_a, axis=0).std(axis=0) / math.sqrt(2.0) == pytest.approx([expected] * 3, rel=0.05)
    g = spec.gps
    assert len(gps) == pytest.approx(40.0 * g.rate_hz, abs=2)
    assert gps_a[:, 0].std() == pytest.approx(g.horizontal_noise_m, rel=0.2)
    assert gps_a[:, 2].std() == pytest.approx(g.vertical_noise_m, rel=0.2)
    assert gps_a[:, 3].std() == pytest.approx(g.horizontal_vel_noise_mps, rel=0.2)
    assert np.mean(gps_a[:, 2]) == pytest.approx(-2.0, abs=4 * g.vertical_noise_m / math.sqrt(len(gps)))
    assert len(baro) == pytest.approx(40.0 * spec.baro.rate_hz, abs=2)


def test_gps_arrives_after_its_delay_and_stops_in_an_outage():
    vehicle, rows = record("tello", 2, 1.0, 2000)
    delay_us = round(vehicle.sensors.gps.delay_s * 1e6)
    arrivals = [(truth.time_us, gps.time_us) for truth, _, _, _, gps in rows if gps is not None]
    assert all(now - measured == delay_us for now, measured in arrivals)
    times = [m for _, m in arrivals]
    assert set(np.diff(times)) == {round(1e6 / vehicle.sensors.gps.rate_hz)}
    vehicle, truths = flying_truth(1000)
    suite = SensorSuite(vehicle.sensors, vehicle.gravity_mps2, np.random.default_rng(0))
    got = []
    for i, truth in enumerate(truths):
        suite.receiver.enabled = i < 500
        suite.update(truth)
        if suite.gps is not None:
            got.append(truth.time_us)
    assert got and max(got) <= truths[500].time_us + delay_us


def test_a_bad_sensor_table_names_the_key(tmp_path: pathlib.Path):
    text = (pathlib.Path(__file__).resolve().parents[2] / "sim/quadrotor/presets/tello.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("noise_m = 0.2", "noise_m = -0.2"))
    with pytest.raises(UserError, match="sensors.baro.noise_m"):
        load_vehicle(bad)
    bad.write_text(text.replace("[sensors.heading]", "[sensors.compass]"))
    with pytest.raises(UserError, match=r"\[sensors.heading\]"):
        load_vehicle(bad)


def test_a_negative_noise_scale_is_refused():
    vehicle = load_vehicle("tello")
    with pytest.raises(ValueError, match="noise scale"):
        SensorSuite(vehicle.sensors, vehicle.gravity_mps2, np.random.default_rng(0), -1.0)

