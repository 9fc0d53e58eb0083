"""The cascade's loops run at their documented rates on simulated time."""

import pytest

from autopilot.flight_control import ATTITUDE_LOOP_HZ, POSITION_LOOP_HZ, RATE_LOOP_HZ, LoopTimer
from sim.quadrotor import PHYSICS_DT_US, PHYSICS_RATE_HZ

pytestmark = pytest.mark.unit


def test_the_loop_rates_nest_as_in_px4():
    assert RATE_LOOP_HZ == PHYSICS_RATE_HZ >= 500
    assert RATE_LOOP_HZ > ATTITUDE_LOOP_HZ > POSITION_LOOP_HZ


@pytest.mark.parametrize("rate_hz", [RATE_LOOP_HZ, ATTITUDE_LOOP_HZ, POSITION_LOOP_HZ])
def test_a_loop_runs_at_its_rate_when_called_every_physics_step(rate_hz):
    timer = LoopTimer(rate_hz)
    runs = [timer.due(step * PHYSICS_DT_US) for step in range(PHYSICS_RATE_HZ)]
    dts = [dt for dt in runs if dt is not None]
    assert len(dts) == rate_hz
    assert dts == pytest.approx([1.0 / rate_hz] * rate_hz)


def test_a_late_loop_reports_the_real_dt_and_restarts_its_schedule():
    timer = LoopTimer(100)
    assert timer.due(0) == pytest.approx(0.01)
    assert timer.due(5_000) is None
    assert timer.due(35_000) == pytest.approx(0.035)  # three periods late: one run, not a burst
    assert timer.due(40_000) is None
    assert timer.due(45_000) == pytest.approx(0.01)
