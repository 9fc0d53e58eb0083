"""The estimator on an analytic flight sampled by the sensor models: convergence, consistency, outage, gating."""

import dataclasses
import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.estimator import Estimator, EstimatorFlags
from sim.frames import quat_conjugate, quat_from_euler, quat_multiply, quat_to_euler
from sim.quadrotor import PHYSICS_DT_US, PHYSICS_RATE_HZ, QuadState, load_vehicle
from sim.sensors import SensorSuite
from tests.unit.estimator_truth import G_MPS2, truth_at

pytestmark = pytest.mark.unit

DT_S = 1.0 / PHYSICS_RATE_HZ
HORIZONTAL = EstimatorFlags.POS_HORIZ_ABS | EstimatorFlags.VELOCITY_HORIZ


class Flight:
    """Truth, sensors and the estimator stepped together at the physics rate."""

    def __init__(self, preset: str = "tello", seed: int = 1, noise_scale: float = 1.0, wrong_start: bool = True):
        vehicle = load_vehicle(preset)
        self.sensors = SensorSuite(vehicle.sensors, G_MPS2, np.random.default_rng(seed), noise_scale)
        self.estimator = Estimator(G_MPS2)
        start = truth_at(0.0)
        if wrong_start:
            yaw = quat_to_euler(start.q_wxyz)[2]
            self.estimator.reset((start.pos_ned_m[0] + 3.0, start.pos_ned_m[1] - 2.0, start.pos_ned_m[2] + 1.0),
                                 (0.5, -0.5, 0.2), quat_from_euler(0.08, -0.05, yaw + 0.5), 0)
        else:
            self.estimator.reset(start.pos_ned_m, start.vel_ned_mps, start.q_wxyz, 0, 0.1, 0.1)
        self.step_count = 0
        self.gps_jump_m = 0.0

    def run(self, seconds: float, every: int = 25) -> list[tuple]:
        """Fly on; every `every` steps record (truth, estimate, position std per axis)."""
        rows = []
        for _ in range(round(seconds / DT_S)):
            self.step_count += 1
            truth = truth_at(self.step_count * DT_S)
            fuse_step(self.sensors, self.estimator, truth, self.gps_jump_m)
            if self.step_count % every == 0:
                e = self.estimator
                rows.append((truth, e.estimate, np.sqrt(np.diag(e.covariance)[:3])))
        return rows


def fuse_step(sensors: SensorSuite, estimator: Estimator, truth: QuadState, gps_north_offset_m: float = 0.0) -> None:
    """One physics step: the sensors sample the truth, the estimator predicts on an IMU sample and fuses
    whatever baro, heading and GPS sample arrived (the GPS moved north by `gps_north_offset_m`)."""
    imu = sensors.update(truth)
    if imu is not None:
        estimator.update(imu, sensors.imu_dt_s)
    if sensors.baro is not None:
        estimator.fuse_baro(sensors.baro)
    if sensors.heading is not None:
        estimator.fuse_heading(sensors.heading)
    if sensors.gps is not None:
        gps = sensors.gps
        if gps_north_offset_m:
            p = gps.pos_ned_m
            gps = dataclasses.replace(gps, pos_ned_m=(p[0] + gps_north_offset_m, p[1], p[2]))
        estimator.fuse_gps(gps)


def position_errors(rows) -> np.ndarray:
    return np.array([np.subtract(est.pos_ned_m, truth.pos_ned_m) for truth, est, _ in rows])


def attitude_error_deg(truth_q, est_q) -> float:
    w = abs(quat_multiply(quat_conjugate(truth_q), est_q)[0])
    return math.degrees(2.0 * math.acos(min(1.0, w)))


@pytest.mark.parametrize("preset", ["tello", "x500"])
def test_converges_from_a_wrong_start_and_tracks_within_its_covariance(preset):
    flight = Flight(preset)
    flight.run(10.0)  # converging: 3 m, 0.7 m/s and 30 degrees of yaw off at the start
    rows = flight.run(30.0)
    errors = position_errors(rows)
    sigmas = np.array([std for _, _, std in rows])
    horizontal_noise = load_vehicle(preset).sensors.gps.horizontal_noise_m
    assert np.sqrt(np.mean(np.sum(errors ** 2, axis=1))) < max(0.2, 0.25 * horizontal_noise)
    assert np.mean(np.abs(errors) <= 3.0 * sigmas) >= 0.95
    assert max(attitude_error_deg(t.q_wxyz, e.q_wxyz) for t, e, _ in rows) < 3.0
    velocity = np.array([np.subtract(e.vel_ned_mps, t.vel_ned_mps) for t, e, _ in rows])
    assert np.sqrt(np.mean(velocity ** 2)) < 0.15
    status = flight.estimator.status()
    assert status.gps_pos_rejected == 0 and status.gps_position_resets == 0
    assert status.flags & (HORIZONTAL | EstimatorFlags.POS_VERT_ABS | EstimatorFlags.ATTITUDE) == (
        HORIZONTAL | EstimatorFlags.POS_VERT_ABS | EstimatorFlags.ATTITUDE)


def test_dead_reckoning_drifts_but_stays_bounded_then_recovers():
    flight = Flight(wrong_start=False)
    flight.run(15.0)
    before = np.abs(position_errors(flight.run(2.0))).max()
    flight.sensors.receiver.enabled = False
    outage = flight.run(3.0)
    drift = np.linalg.norm(position_errors(outage), axis=1)
    status = flight.estimator.status()
    assert status.dead_reckoning
    assert status.flags & HORIZONTAL == HORIZONTAL  # still valid inside PX4's 5 s no-aiding timeout
    assert drift[-1] > before  # it drifts ...
    assert drift.max() < 1.5  # ... within a bound over 3 s on the accelerometer alone
    sigma_end = outage[-1][2]
    assert status.pos_horiz_accuracy_m == pytest.approx(max(sigma_end[0], sigma_end[1]))
    assert np.all(np.abs(position_errors(outage)) <= 3.0 * np.array([s for _, _, s in outage]) + 0.05)
    flight.run(6.0)  # past the 5 s limit the horizontal estimate is no longer valid
    assert not flight.estimator.status().flags & EstimatorFlags.POS_HORIZ_ABS
    flight.sensors.receiver.enabled = True
    rows = flight.run(5.0)
    assert np.linalg.norm(position_errors(rows[-20:]), axis=1).max() < 0.4
    assert flight.estimator.status().flags & HORIZONTAL == HORIZONTAL


def test_innovation_gating_rejects_a_50_m_gps_jump_and_resets_only_if_it_lasts():
    flight = Flight(wrong_start=False)
    flight.run(10.0)
    fused = flight.estimator.status().gps_pos_fused
    flight.gps_jump_m = 50.0
    rows = flight.run(2.0)
    status = flight.estimator.status()
    assert status.gps_pos_rejected >= 18 and status.gps_pos_fused == fused
    assert status.flags & EstimatorFlags.GPS_GLITCH
    assert status.pos_horiz_test_ratio > 1.0
    assert np.abs(position_errors(rows)).max() < 0.5  # the glitch moved nothing
    flight.run(4.0)  # rejected for longer than 5 s: the position follows the GPS, as EKF2 does
    assert flight.estimator.status().gps_position_resets == 1
    assert flight.estimator.estimate.pos_ned_m[0] - truth_at(flight.step_count * DT_S).pos_ned_m[0] == pytest.approx(
        50.0, abs=1.0)


def test_the_same_seed_gives_the_same_estimates():
    a, b = Flight(seed=4).run(3.0), Flight(seed=4).run(3.0)
    assert [r[1] for r in a] == [r[1] for r in b]
    assert [r[1] for r in Flight(seed=5).run(3.0)] != [r[1] for r in a]


def test_noise_off_estimates_the_truth_closely():
    flight = Flight(noise_scale=0.0, wrong_start=False)
    rows = flight.run(10.0)[100:]
    assert np.abs(position_errors(rows)).max() < 0.05
    assert max(attitude_error_deg(t.q_wxyz, e.q_wxyz) for t, e, _ in rows) < 0.1


def test_flags_are_mavlinks():
    for flag in EstimatorFlags:
        assert flag.value == getattr(mavlink, f"ESTIMATOR_{flag.name}")


def test_a_long_gps_rejection_resets_the_velocity_with_the_position():
    """A crashed vehicle at rest on its side, its estimate still moving at 20 m/s (the impact's speed):
    GPS is rejected until the 5 s reset, which must take the velocity too (EKF2 resets both), or
    the estimate runs away again and jumps back every 5 s."""
    vehicle = load_vehicle("tello")
    sensors = SensorSuite(vehicle.sensors, G_MPS2, np.random.default_rng(2))
    on_its_side = quat_from_euler(math.pi / 2, 0.0, 0.3)
    estimator = Estimator(G_MPS2)
    estimator.reset((0.0, 0.0, -0.1), (20.0, 0.0, 0.0), on_its_side, 0, 0.05, 0.05)
    errors, speeds = [], []
    for step in range(round(20.0 / DT_S)):
        truth = QuadState(step * PHYSICS_DT_US, (0.0, 0.0, -0.1), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), on_its_side,
                          (0.0, 0.0, 0.0), (0.0,) * 4)
        fuse_step(sensors, estimator, truth)
        if step * DT_S > 7.0:  # after the reset (the first rejection, then 5 s)
            errors.append(math.dist(estimator.estimate.pos_ned_m, truth.pos_ned_m))
            speeds.append(math.hypot(*estimator.estimate.vel_ned_mps))
    status = estimator.status()
    assert status.gps_position_resets == 1  # once, not every 5 s
    assert status.gps_pos_rejected > 0
    assert max(errors) < 1.0 and max(speeds) < 0.5
