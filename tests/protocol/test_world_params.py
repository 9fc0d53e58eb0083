"""The simulated world's parameters over the wire, and the run's reproducibility, on the in-process vehicle.

SIM_WIND_* and TH_SENS_NOISE take effect on the next step after PARAM_SET; a refused value
is echoed with the old one. With the noise off and no wind two runs are bit-identical; with
the noise on, the same seed gives the same run and another seed another.
"""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import FlightMode
from sim.quadrotor import PHYSICS_DT_US
from tests.autopilot_process import in_process_vehicle, over_the_wire

pytestmark = pytest.mark.protocol

M = mavlink


def set_param(vehicle, name, value, now_us=0):
    msg = M.MAVLink_param_set_message(vehicle.system_id, 1, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
    vehicle.handle(1, over_the_wire(msg), now_us)
    return [m for _, m in vehicle.drain_outbox() if m.get_msgId() == M.MAVLINK_MSG_ID_PARAM_VALUE]


def fly(vehicle, now_us, seconds, until=None):
    for _ in range(round(seconds * 1e6 / PHYSICS_DT_US)):
        vehicle.step(now_us)
        now_us += PHYSICS_DT_US
        if until is not None and until(vehicle):
            break
    vehicle.drain_outbox()
    return now_us


def hovering(sensor_noise=0.0, seed=0):
    vehicle = in_process_vehicle(instance=6, sensor_noise=sensor_noise, seed=seed)
    assert vehicle.commander.arm(vehicle.landed, 0).accepted
    assert vehicle.commander.takeoff(None, vehicle.state, vehicle.landed, 0).accepted
    now_us = fly(vehicle, 0, 15.0, until=lambda v: v.commander.mode is FlightMode.LOITER)
    assert vehicle.commander.mode is FlightMode.LOITER
    return vehicle, fly(vehicle, now_us, 2.0)


@pytest.mark.parametrize("name, bad", [
    ("SIM_WIND_SPD", -1.0), ("SIM_WIND_SPD", math.inf), ("SIM_WIND_SPD", math.nan), ("SIM_WIND_SPD", 51.0),
    ("SIM_WIND_DIR", 361.0), ("SIM_WIND_TURB", 10.5), ("SIM_WIND_TURB", -0.1), ("TH_SENS_NOISE", -1.0),
    ("TH_WIND_TURB_L", 0.0),
])
def test_a_bad_world_parameter_is_refused_with_the_old_value(name, bad):
    vehicle = in_process_vehicle(instance=6)
    old = vehicle.store.get(name)
    (echo,) = set_param(vehicle, name, bad)
    assert echo.param_id == name and echo.param_value == old
    assert vehicle.store.get(name) == old


def test_wind_set_in_a_hover_pushes_the_vehicle_off_and_it_recovers():
    vehicle, now_us = hovering()
    hold = vehicle.setpoint.pos_ned_m
    (echo,) = set_param(vehicle, "SIM_WIND_SPD", 8.0, now_us)  # from the south (SIM_WIND_DIR 180): pushes north
    assert echo.param_value == 8.0
    drift = []
    for _ in range(150):  # 15 s of simulated time, a sample every 0.1 s
        now_us = fly(vehicle, now_us, 0.1)
        drift.append(math.dist(vehicle.sim.state.pos_ned_m, hold))
    assert 0.15 < max(drift) < 0.5  # the wind moved it downwind until the velocity integrator took the drag
    recovered_s = 0.1 * next(i for i, d in enumerate(drift) if i > drift.index(max(drift)) and d < 0.1)
    assert recovered_s < 10.0
    assert drift[-1] < 0.05 and vehicle.sim.crash is None


def test_noise_off_and_calm_air_give_bit_identical_runs():
    (a, _), (b, _) = hovering(), hovering()
    assert a.sim.state == b.sim.state and a.estimation.estimate == b.estimation.estimate


def test_the_same_seed_gives_the_same_noisy_windy_run_and_another_seed_another():
    runs = []
    for seed in (3, 3, 4):
        vehicle = in_process_vehicle(instance=6, sensor_noise=1.0, seed=seed)
        vehicle.store.set_many({"SIM_WIND_SPD": 3.0, "SIM_WIND_TURB": 1.0})
        fly(vehicle, 0, 1.0)
        runs.append((vehicle.sim.state, vehicle.estimation.estimate))
    assert runs[0] == runs[1]
    assert runs[0][1] != runs[2][1]


def test_sensor_noise_is_live():
    vehicle = in_process_vehicle(instance=6, sensor_noise=0.0)
    now_us = fly(vehicle, 0, 0.5)
    assert vehicle.estimation.gps.pos_ned_m == pytest.approx(vehicle.sim.state.pos_ned_m, abs=1e-9)
    set_param(vehicle, "TH_SENS_NOISE", 1.0, now_us)
    fly(vehicle, now_us, 0.5)
    assert math.dist(vehicle.estimation.gps.pos_ned_m, vehicle.sim.state.pos_ned_m) > 1e-3
