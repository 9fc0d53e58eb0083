"""Ground contact and crashes: resting, takeoff, landing on the floor and on block tops, crash events."""

import math

import pytest

from sim.errors import UserError
from sim.quadrotor import PHYSICS_RATE_HZ, QuadrotorSim, load_vehicle
from sim.world import World, parse_map

pytestmark = pytest.mark.unit

DT_S = 1.0 / PHYSICS_RATE_HZ
TELLO = load_vehicle("tello")
HALF_Z = TELLO.box_half_extents_m[2]

# Line 3: a 1 m high block to land on; line 4: a slab overhead; line 5: a thin sheet higher up.
MAP_TEXT = """boundary 0 0 0 20 20 8
# blocks
block 2 2 0 4 4 1 255 0 0
block 8 8 2 10 10 2.5 0 255 0
block 14 14 5 16 16 5.01 0 0 255
"""


def world() -> World:
    return World(parse_map(MAP_TEXT, "test.txt"), margin_m=0.1, vehicle_half_extents_m=TELLO.box_half_extents_m)


def on_floor(x_m: float, y_m: float, up_m: float = 0.0) -> tuple[float, float, float]:
    """NED box centre for a vehicle whose bottom is up_m above the floor at map point (x, y)."""
    return (y_m, x_m, -(up_m + HALF_Z))


def run(sim: QuadrotorSim, cmd, seconds: float) -> None:
    for _ in range(round(seconds / DT_S)):
        sim.step(cmd, DT_S)


def test_rests_on_the_floor_without_sinking_bouncing_or_sliding():
    sim = QuadrotorSim(TELLO, world(), on_floor(6.0, 6.0), yaw_rad=0.3)
    assert sim.landed
    start = sim.state
    run(sim, (0.45, 0.2, 0.45, 0.2), 2.0)  # below the weight, and lopsided
    assert sim.landed and sim.crash is None
    assert sim.state.pos_ned_m == start.pos_ned_m
    assert sim.state.vel_ned_mps == (0.0, 0.0, 0.0)
    assert sim.state.q_wxyz == pytest.approx(start.q_wxyz)


def test_a_spawn_just_above_the_floor_starts_landed_on_it():
    sim = QuadrotorSim(TELLO, world(), on_floor(6.0, 6.0, up_m=0.0005))
    assert sim.landed
    assert sim.state.pos_ned_m[2] == pytest.approx(-HALF_Z)


def test_takes_off_when_thrust_exceeds_weight_and_lands_again():
    sim = QuadrotorSim(TELLO, world(), on_floor(6.0, 6.0))
    run(sim, (0.55,) * 4, 1.0)
    assert not sim.landed
    height_m = -sim.state.pos_ned_m[2] - HALF_Z
    assert height_m > 0.1
    run(sim, (0.47,) * 4, 6.0)  # slightly below hover: sink back gently
    assert sim.landed and sim.crash is None
    assert sim.state.pos_ned_m[2] == pytest.approx(-HALF_Z)
    assert sim.state.pos_ned_m[:2] == pytest.approx((6.0, 6.0))


def test_lands_on_a_block_top_and_rests_there():
    sim = QuadrotorSim(TELLO, world(), on_floor(3.0, 3.0, up_m=1.2))  # 0.2 m above the block's top
    assert not sim.landed
    run(sim, (0.0,) * 4, 1.0)
    assert sim.landed and sim.crash is None
    assert sim.state.pos_ned_m[2] == pytest.approx(-(1.0 + HALF_Z))


def test_a_hard_touchdown_is_a_crash():
    sim = QuadrotorSim(TELLO, world(), on_floor(6.0, 6.0, up_m=1.5))
    run(sim, (0.0,) * 4, 1.0)
    assert sim.crash is not None and not sim.landed
    assert "the floor at" in sim.crash.what
    on_block = QuadrotorSim(TELLO, world(), on_floor(3.0, 3.0, up_m=2.5))
    run(on_block, (0.0,) * 4, 1.0)
    assert on_block.crash is not None and "the top of the block at test.txt:3" in on_block.crash.what


def test_climbing_into_a_block_is_a_crash_naming_its_line_and_the_vehicle_stops():
    sim = QuadrotorSim(TELLO, world(), on_floor(9.0, 9.0))
    run(sim, (0.7,) * 4, 3.0)
    crash = sim.crash
    assert crash is not None
    assert "test.txt:4" in crash.what
    # The box top touches the slab's bottom (2 m) within one step of travel.
    assert -crash.pos_ned_m[2] + HALF_Z == pytest.approx(2.0, abs=0.02)
    frozen = sim.state
    run(sim, (1.0,) * 4, 0.5)
    assert sim.state.pos_ned_m == frozen.pos_ned_m and sim.state.vel_ned_mps == (0.0, 0.0, 0.0)
    assert sim.state.time_us == frozen.time_us + 500_000


def test_a_thin_sheet_is_not_missed_at_full_climb_speed():
    sim = QuadrotorSim(TELLO, world(), on_floor(15.0, 15.0))
    run(sim, (1.0,) * 4, 3.0)
    assert sim.crash is not None and "test.txt:5" in sim.crash.what


def test_the_ceiling_and_the_walls_are_crashes():
    sim = QuadrotorSim(TELLO, world(), on_floor(12.0, 4.0))
    run(sim, (1.0,) * 4, 3.0)
    assert sim.crash is not None and "ceiling z = 8" in sim.crash.what
    wall = QuadrotorSim(TELLO, world(), on_floor(6.0, 0.4, up_m=2.0))
    run(wall, (0.55, 0.45, 0.55, 0.45), 4.0)  # nose up: accelerates backwards (south), towards y = 0
    assert wall.crash is not None and "wall y = 0" in wall.crash.what


def test_a_spawn_inside_a_block_is_a_user_error():
    with pytest.raises(UserError, match=r"test.txt:3"):
        QuadrotorSim(TELLO, world(), on_floor(3.0, 3.0, up_m=0.5))


def test_without_a_world_the_floor_is_down_zero():
    sim = QuadrotorSim(TELLO, None, (0.0, 0.0, -HALF_Z))
    assert sim.landed
    run(sim, (0.6,) * 4, 0.5)
    assert not sim.landed and math.isfinite(sim.state.pos_ned_m[2])


def test_a_crash_names_the_map_by_its_file_name_for_a_short_statustext():
    deep = World(parse_map(MAP_TEXT, "/a/long/folder/of/runs/test.txt"), margin_m=0.1,
                 vehicle_half_extents_m=TELLO.box_half_extents_m)
    sim = QuadrotorSim(TELLO, deep, on_floor(9.0, 9.0))
    run(sim, (0.7,) * 4, 3.0)
    assert sim.crash is not None and "the block at test.txt:4 " in sim.crash.what and "folder" not in sim.crash.what


def test_a_touchdown_sliding_sideways_faster_than_the_limit_is_a_crash():
    sim = QuadrotorSim(TELLO, world(), on_floor(6.0, 6.0, up_m=0.3))
    sim._s = sim._s[:3] + (0.0, 4.0, 0.5) + sim._s[6:]  # 4 m/s east, sinking at 0.5 m/s
    run(sim, (TELLO.hover_cmd * 0.9,) * 4, 1.0)
    assert sim.crash is not None and sim.crash.what.startswith("the floor at 3.9 m/s")  # drag took 0.1 m/s


def test_a_touchdown_tipped_beyond_45_degrees_is_a_crash():
    from sim.frames import quat_from_euler

    sim = QuadrotorSim(TELLO, world(), on_floor(6.0, 6.0, up_m=0.3))
    sim._s = sim._s[:6] + quat_from_euler(math.radians(50.0), 0.0, 0.0) + sim._s[10:]
    run(sim, (0.0,) * 4, 1.0)
    assert sim.crash is not None and "tilted 5" in sim.crash.what and "tips over" in sim.crash.what
