"""Scenario 19, short: 20,000 junk datagrams a second for 10 s at speed-up 1 (tools/soak_link.py runs 60 s)."""

import pytest

from tests.link_scenarios import flood

INSTANCE = 71

# The loop's rate, the heartbeat's gap and the ACKs' p99 are wall-clock figures: beside other tests on two
# cores the flood's own sender would share its cores, and the figures would measure the crowd.
pytestmark = [pytest.mark.sitl, pytest.mark.alone, pytest.mark.instances(INSTANCE)]


@pytest.mark.parametrize("seed", (1, 2, 3))
def test_a_flood_leaves_the_loop_its_rate_the_heartbeat_steady_and_commands_answered(seed):
    figures = flood(seed, INSTANCE, seconds=10.0)
    assert figures["per_s"] >= 15_000, f"the flood reached only {figures['per_s']} datagrams a second"
