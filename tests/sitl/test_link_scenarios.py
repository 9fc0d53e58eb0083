"""The bad-link scenarios through the real treehop-link against the real autopilot, 3 seeds each
(tools/soak_link.py runs the same over 20 seeds and prints their figures)."""

import pytest

from tests.link_scenarios import SCENARIOS, run_scenario

pytestmark = pytest.mark.sitl

SEEDS = (1, 2, 3)
# One instance per scenario (60-74 are the bad-link tests'), so a leftover of one never meets another.
INSTANCES = {"mission_500": 60, "abort_silent": 61, "abort_cancel": 62, "abort_bad_item": 63,
             "competing_count": 64, "parameters": 65, "commands": 66, "reached": 67,
             "request_retransmit": 68, "loiter_nan": 69, "timesync": 70}


def test_every_scenario_that_passes_today_is_in_the_suite():
    assert set(INSTANCES) == {name for name, s in SCENARIOS.items() if not s.fails_today}


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", [pytest.param(name, marks=pytest.mark.instances(instance))
                                  for name, instance in INSTANCES.items()])
def test_scenario_under_lp_20_25(name, seed):
    figures = run_scenario(name, seed, INSTANCES[name])
    assert figures
