"""A short run of tools/fuzz_link.py: every handled message id fuzzed over a real socket (scenarios 16-18)."""

import pytest

from tools.fuzz_link import fuzz

INSTANCE = 67

# At speed-up 1 the heartbeat's gap (at most 1.5 s) is a wall-clock figure: beside other tests on two cores
# the fuzzer's own sender would share the autopilot's cores, and the figure would measure the crowd.
pytestmark = [pytest.mark.sitl, pytest.mark.alone, pytest.mark.instances(INSTANCE)]


@pytest.mark.parametrize("seed", (1, 2, 3))
def test_the_autopilot_survives_fuzzing_and_answers_afterwards(seed):
    figures = fuzz(minutes=10 / 60, seed=seed, rate_per_s=3000, instance=INSTANCE)
    assert figures["passed"], figures.get("failure")
    assert figures["message_ids"] >= 20 and figures["datagrams"] > 10_000
