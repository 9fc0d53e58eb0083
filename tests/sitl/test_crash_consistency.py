"""Scenario 24 in the suite: kill -9 at random moments while parameters, the mission and the key change over the
wire; the state folder holds the old or the new state, and the next start runs with it. The suite runs
SUITE_TRIALS; `tools/soak_crash.py` runs the scenario's 50 (tests/sitl/crash_trials.py has the checks)."""

import pytest

from tests.sitl.crash_trials import CrashSeries

INSTANCE = 143
pytestmark = [pytest.mark.sitl, pytest.mark.instances(INSTANCE)]
SUITE_TRIALS = 6


def test_kill_9_at_random_moments_leaves_the_old_or_the_new_state(tmp_path) -> None:
    series = CrashSeries(INSTANCE, tmp_path / "state", seed=24)
    for _ in range(SUITE_TRIALS):
        series.trial()
    outcomes = series.outcomes
    assert sum(o.writes_sent for o in outcomes) > 10 * SUITE_TRIALS, "the writer hardly wrote before the kills"
    assert any(o.params_changed for o in outcomes) and any(o.mission_changed for o in outcomes)
    series.reset()
