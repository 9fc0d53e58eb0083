"""Rigid-body dynamics and rotors: hover equilibrium, free fall, quaternion norm, torque response, motor lag."""

import dataclasses
import math

import pytest

from sim.errors import UserError
from sim.quadrotor import PHYSICS_RATE_HZ, QuadrotorSim, load_vehicle, preset_names
from sim.quadrotor.motors import MotorLag

pytestmark = pytest.mark.unit

DT_S = 1.0 / PHYSICS_RATE_HZ


def airborne(preset: str = "tello") -> QuadrotorSim:
    return QuadrotorSim(load_vehicle(preset), None, (0.0, 0.0, -10.0))


def run(sim: QuadrotorSim, cmd, seconds: float) -> None:
    for _ in range(round(seconds / DT_S)):
        sim.step(cmd, DT_S)


def test_physics_rate_is_at_least_500_hz():
    assert PHYSICS_RATE_HZ >= 500


@pytest.mark.parametrize("preset", ["tello", "x500"])
def test_hover_command_is_an_equilibrium(preset):
    vehicle = dataclasses.replace(load_vehicle(preset), motor_time_constant_s=0.0)
    sim = QuadrotorSim(vehicle, None, (1.0, 2.0, -10.0), yaw_rad=0.7)
    run(sim, (vehicle.hover_cmd,) * 4, 3.0)
    assert sim.state.pos_ned_m == pytest.approx((1.0, 2.0, -10.0), abs=1e-9)
    assert sim.state.acc_ned_mps2 == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert sim.state.rate_frd_radps == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_with_motor_lag_the_vehicle_sags_while_the_rotors_spin_up_then_stops():
    vehicle = load_vehicle("tello")
    sim = QuadrotorSim(vehicle, None, (0.0, 0.0, -10.0))
    run(sim, (vehicle.hover_cmd,) * 4, 0.1)
    sag_mps = sim.state.vel_ned_mps[2]
    run(sim, (vehicle.hover_cmd,) * 4, 3.0)
    assert 0.05 < sag_mps < 0.3  # about g * tau
    # Only drag slows it now, with time constant m / c = 8 s.
    assert sim.state.vel_ned_mps[2] == pytest.approx(sag_mps * math.exp(-3.0 / 8.0), rel=0.02)


def test_tello_hovers_at_half_command_as_the_course_says():
    assert load_vehicle("tello").hover_cmd == pytest.approx(0.5)


def test_free_fall_accelerates_at_gravity():
    sim = airborne()
    sim.step((0.0,) * 4, DT_S)
    assert sim.state.acc_ned_mps2[2] == pytest.approx(9.81, abs=2e-3)  # drag has barely begun
    run(sim, (0.0,) * 4, 0.5)
    # Linear drag takes a little off: 0.01 N/(m/s) on 80 g at ~5 m/s is 0.6 m/s^2.
    assert 9.0 < sim.state.acc_ned_mps2[2] < 9.81
    assert sim.state.vel_ned_mps[2] == pytest.approx(4.8, abs=0.2)


def test_quaternion_stays_unit_under_spin_and_tumble():
    sim = airborne()
    run(sim, (0.9, 0.1, 0.7, 0.3), 1.5)
    w, x, y, z = sim.state.q_wxyz
    assert math.sqrt(w * w + x * x + y * y + z * z) == pytest.approx(1.0, abs=1e-12)
    assert max(abs(r) for r in sim.state.rate_frd_radps) > 1.0


@pytest.mark.parametrize("cmd, axis, sign", [
    ((0.4, 0.6, 0.6, 0.4), 0, +1),  # left rotors (2, 3) harder: roll right, positive about x
    ((0.6, 0.4, 0.6, 0.4), 1, +1),  # front rotors (1, 3) harder: nose up, positive about y
    ((0.6, 0.6, 0.4, 0.4), 2, +1),  # counter-clockwise rotors (1, 2) harder: positive yaw
])
def test_differential_thrust_turns_the_body_about_the_expected_axis(cmd, axis, sign):
    sim = airborne()
    run(sim, cmd, 0.2)
    rates = sim.state.rate_frd_radps
    assert sign * rates[axis] > 0.05
    assert all(abs(rates[i]) < 1e-9 for i in range(3) if i != axis)


def test_motor_lag_is_first_order_and_zero_lag_is_instant():
    lag = MotorLag(0.02)
    for _ in range(10):  # 20 ms: one time constant
        lag.step((1.0, 0.0, 0.5, 0.5), 0.002)
    assert lag.output[0] == pytest.approx(1.0 - math.exp(-1.0), rel=1e-9)
    assert lag.output[1] == 0.0
    instant = MotorLag(0.0)
    assert instant.step((0.3, 0.4, 0.5, 0.6), 0.002) == (0.3, 0.4, 0.5, 0.6)


def test_rotor_commands_are_clamped_and_nan_counts_as_zero():
    sim = airborne()
    sim.step((2.0, -1.0, math.nan, 0.5), DT_S)
    assert sim.state.rotor_cmd == (1.0, 0.0, 0.0, 0.5)


def test_non_positive_step_is_refused():
    with pytest.raises(ValueError):
        airborne().step((0.5,) * 4, 0.0)


def test_presets_load_with_units_and_bad_presets_are_user_errors(tmp_path):
    assert {"tello", "x500"} <= set(preset_names())
    x500 = load_vehicle("x500")
    assert 1.5 < x500.mass_kg < 2.5 and x500.box_half_extents_m != load_vehicle("tello").box_half_extents_m
    with pytest.raises(UserError, match="unknown vehicle"):
        load_vehicle("nonesuch")
    bad = tmp_path / "bad.toml"
    bad.write_text(
        (load_vehicle.__globals__["PRESETS_DIR"] / "tello.toml").read_text().replace("mass_kg = 0.08", "mass_kg = -1")
    )
    with pytest.raises(UserError, match=r"bad.toml: mass_kg = -1"):
        load_vehicle(bad)
