"""Simulated time and its drivers; the real-time driver is tested against a fake wall clock."""

import pytest

from sim.clock import FreeRunningDriver, RealTimeDriver, SimClock
from sim.errors import UserError

pytestmark = pytest.mark.unit


class FakeWall:
    """A wall clock that moves only when slept on or told to."""

    def __init__(self) -> None:
        self.now_s = 100.0
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now_s

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now_s += seconds


def test_sim_clock_counts_integer_microseconds_and_only_forward():
    clock = SimClock()
    assert clock.now_us() == 0
    assert clock.advance_us(2000) == 2000 and clock.now_us() == 2000
    with pytest.raises(ValueError):
        clock.advance_us(0)


def test_free_running_never_waits():
    driver = FreeRunningDriver()
    assert driver.seconds_until(10**12) == 0.0
    driver.wait_until(10**12)


@pytest.mark.parametrize("speedup", [1.0, 10.0, 0.5])
def test_real_time_paces_sim_time_at_the_speed_factor(speedup):
    wall = FakeWall()
    driver = RealTimeDriver(speedup, wall_s=wall, sleep_s=wall.sleep)
    driver.wait_until(0)
    driver.wait_until(1_000_000)
    assert wall.now_s == pytest.approx(100.0 + 1.0 / speedup)


def test_the_schedule_is_absolute_so_oversleeping_does_not_accumulate():
    wall = FakeWall()
    driver = RealTimeDriver(1.0, wall_s=wall, sleep_s=lambda s: wall.sleep(s + 0.001))  # each sleep 1 ms long
    driver.wait_until(0)
    for step in range(1, 101):
        wall.now_s += 0.0005  # the work of one step
        driver.wait_until(step * 10_000)
    assert wall.now_s - 100.0 == pytest.approx(1.0, abs=0.0021)  # one step's error, not 100


def test_seconds_until_answers_without_sleeping():
    wall = FakeWall()
    driver = RealTimeDriver(2.0, max_catch_up_s=1.0, wall_s=wall, sleep_s=wall.sleep)
    assert driver.seconds_until(0) == 0.0
    assert driver.seconds_until(1_000_000) == pytest.approx(0.5)
    wall.now_s += 0.6
    assert driver.seconds_until(1_000_000) == pytest.approx(-0.1)
    assert wall.slept == []


def test_falling_far_behind_reanchors_instead_of_sprinting():
    wall = FakeWall()
    driver = RealTimeDriver(1.0, max_catch_up_s=0.25, wall_s=wall, sleep_s=wall.sleep)
    driver.wait_until(0)
    wall.now_s += 5.0  # the process was stalled
    assert driver.seconds_until(1_000_000) == 0.0 and driver.late_count == 1
    assert driver.seconds_until(1_500_000) == pytest.approx(0.5)


def test_the_catch_up_bound_is_simulated_time_so_a_fast_loop_never_bursts():
    """At 20x, the default 0.5 s of simulated catch-up is 25 ms of wall time: a 20 ms stall is made up,
    a 40 ms one re-anchors."""
    wall = FakeWall()
    driver = RealTimeDriver(20.0, wall_s=wall, sleep_s=wall.sleep)
    driver.wait_until(0)
    wall.now_s += 0.020
    assert driver.seconds_until(0) == pytest.approx(-0.020) and driver.late_count == 0
    wall.now_s += 0.020
    assert driver.seconds_until(0) == 0.0 and driver.late_count == 1


@pytest.mark.parametrize("speedup", [0.0, -1.0, float("nan"), float("inf"), "fast"])
def test_a_bad_speed_factor_is_a_user_error(speedup):
    with pytest.raises(UserError, match="speed-up"):
        RealTimeDriver(speedup)
