"""Drag on the air-relative velocity: still air changes no bit of today's dynamics; wind pushes the vehicle."""

import hashlib
import math

import pytest

from sim.quadrotor import PHYSICS_RATE_HZ, QuadrotorSim, load_vehicle

pytestmark = pytest.mark.unit

DT_S = 1.0 / PHYSICS_RATE_HZ

# SHA-256 of repr(state) after each of 3000 steps of the scripted commands below, recorded with the
# dynamics as they were before wind existed (drag on the ground velocity): a regression fingerprint.
STILL_AIR_FINGERPRINTS = {
    "tello": "004adf371e00d9a5dfb61450ebb21b2a72f1d3eebe005b80e89d6ff9214d910e",
    "x500": "0889f54454f73b5519c27882d15941ef3ed5b2bf35c4fcee1a6ac6c5d6fa3f49",
}


def scripted_run(preset: str, set_still_air: bool) -> str:
    vehicle = load_vehicle(preset)
    sim = QuadrotorSim(vehicle, None, (0.0, 0.0, -0.0))
    digest = hashlib.sha256()
    u = vehicle.hover_cmd
    for i in range(3000):
        t = i * DT_S
        if set_still_air:
            sim.set_wind((0.0, 0.0, 0.0))
        cmd = (u * (1.15 + 0.05 * math.sin(3 * t)), u * (1.15 + 0.05 * math.cos(2 * t)),
               u * (1.15 - 0.04 * math.sin(5 * t)), u * (1.15 + 0.03 * math.cos(7 * t)))
        sim.step(cmd, DT_S)
        digest.update(repr(sim.state).encode())
    return digest.hexdigest()


@pytest.mark.parametrize("preset", sorted(STILL_AIR_FINGERPRINTS))
@pytest.mark.parametrize("set_still_air", [False, True])
def test_still_air_is_bit_identical_to_the_dynamics_without_wind(preset, set_still_air):
    assert scripted_run(preset, set_still_air) == STILL_AIR_FINGERPRINTS[preset]


@pytest.mark.parametrize("preset", ["tello", "x500"])
def test_a_vehicle_left_in_wind_drifts_to_the_wind_speed(preset):
    vehicle = load_vehicle(preset)
    sim = QuadrotorSim(vehicle, None, (0.0, 0.0, -50.0))
    sim.set_wind((0.0, 3.0, 0.0))
    tau_s = vehicle.mass_kg / vehicle.drag_linear_nspm
    for _ in range(round(tau_s / DT_S)):
        sim.step((vehicle.hover_cmd,) * 4, DT_S)
    # Linear drag: v(t) = w (1 - exp(-t / tau)); after one time constant 63 % of the wind speed (the rotor lag
    # costs a few steps at the start).
    assert sim.state.vel_ned_mps[1] == pytest.approx(3.0 * (1.0 - math.exp(-1.0)), rel=0.01)
    assert abs(sim.state.vel_ned_mps[0]) < 1e-9


def test_a_landed_vehicle_is_not_blown_away():
    vehicle = load_vehicle("tello")
    sim = QuadrotorSim(vehicle, None, (0.0, 0.0, -vehicle.box_half_extents_m[2]))
    sim.set_wind((5.0, 0.0, 0.0))
    for _ in range(100):
        sim.step((0.0,) * 4, DT_S)
    assert sim.landed and sim.state.vel_ned_mps == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("bad", [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0)])
def test_a_non_finite_wind_is_refused_and_changes_nothing(bad):
    sim = QuadrotorSim(load_vehicle("tello"), None, (0.0, 0.0, -5.0))
    sim.set_wind((1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="finite"):
        sim.set_wind(bad)
    assert sim.wind_ned_mps == (1.0, 2.0, 3.0)
