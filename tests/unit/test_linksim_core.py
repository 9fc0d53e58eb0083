"""The lossy link's decision core with a fake clock: loss, latency, jitter, duplicates, reordering, bandwidth."""

import argparse

import numpy as np
import pytest

from gcs.linksim import Direction, Impairment, LinkCore, lossy
from gcs.linksim.core import MAX_BACKLOG_S
from gcs.linksim.relay import Outage

pytestmark = pytest.mark.unit

UP, DOWN = Direction.UP, Direction.DOWN
CLEAN = Impairment(delay_ms=0.0)


def run(core: LinkCore, direction: Direction, count: int, period_us: int = 1000, size: int = 40) -> list:
    """Submit `count` numbered datagrams `period_us` apart, then collect every delivery (time, number)."""
    out = []
    for i in range(count):
        now = i * period_us
        out += core.due(now)
        core.submit(direction, i.to_bytes(4, "little") + bytes(size - 4), now)
    out += core.due(10**12)
    return [(d.due_us, int.from_bytes(d.data[:4], "little")) for d in out]


def test_a_clean_link_delivers_everything_at_once_in_order():
    core = LinkCore(CLEAN, CLEAN, np.random.default_rng(1))
    got = run(core, UP, 100)
    assert [n for _, n in got] == list(range(100))
    assert [t for t, _ in got] == [n * 1000 for n in range(100)]
    counts = core.counts(UP)
    assert (counts.received, counts.delivered, counts.dropped) == (100, 100, 0)


def test_loss_is_near_its_probability_and_each_direction_on_its_own():
    core = LinkCore(lossy(20, 0), lossy(0, 0), np.random.default_rng(3))
    up = run(core, UP, 20_000)
    down = run(core, DOWN, 1000)
    assert 0.19 < 1 - len(up) / 20_000 < 0.21
    assert len(down) == 1000
    assert core.counts(UP).dropped == 20_000 - len(up)


def test_the_same_seed_gives_the_same_fates_and_another_seed_others():
    def fates(seed):
        up = Impairment(drop_pct=20, jitter_ms=25, duplicate_pct=5)
        core = LinkCore(up, lossy(20, 25), np.random.default_rng(seed))
        return run(core, UP, 500)

    assert fates(7) == fates(7)
    assert fates(7) != fates(8)


def test_one_directions_traffic_does_not_change_the_others_fates():
    def up_fates(down_traffic: int):
        core = LinkCore(lossy(20, 25), lossy(20, 25), np.random.default_rng(5))
        run(core, DOWN, down_traffic)
        return run(core, UP, 300)

    assert up_fates(0) == up_fates(777)


def test_latency_is_the_delay_plus_minus_the_jitter_and_jitter_reorders():
    core = LinkCore(lossy(0, 25), CLEAN, np.random.default_rng(2))
    sent_us = {n: n * 1000 for n in range(2000)}
    got = run(core, UP, 2000)
    latency_ms = np.array([(t - sent_us[n]) / 1000 for t, n in got])
    assert latency_ms.min() >= 25.0 and latency_ms.max() <= 75.0 + 1e-3
    assert latency_ms.min() < 27.0 and latency_ms.max() > 73.0
    assert abs(latency_ms.mean() - 50.0) < 1.5
    order = [n for _, n in got]
    assert order != sorted(order)


def test_delays_are_in_simulated_time():
    core = LinkCore(lossy(0, 0), CLEAN, np.random.default_rng(0), speedup=10.0)
    assert run(core, UP, 1) == [(5000, 0)]


def test_duplicates_arrive_twice_and_are_counted():
    core = LinkCore(Impairment(delay_ms=10, duplicate_pct=30), CLEAN, np.random.default_rng(4))
    got = [n for _, n in run(core, UP, 5000)]
    twice = sum(1 for n in set(got) if got.count(n) == 2)
    assert twice == core.counts(UP).duplicated and 0.28 < twice / 5000 < 0.32
    assert len(got) == 5000 + twice


def test_reordered_datagrams_are_overtaken_by_those_behind_them():
    core = LinkCore(Impairment(delay_ms=10, reorder_pct=10, reorder_ms=30), CLEAN, np.random.default_rng(6))
    got = run(core, UP, 1000, period_us=5000)
    order = [n for _, n in got]
    assert sorted(order) == list(range(1000))
    overtaken = sum(1 for i, n in enumerate(order) if any(m < n for m in order[i + 1:i + 10]))
    assert overtaken > 0 and core.counts(UP).reordered > 50


def test_the_bandwidth_cap_spaces_datagrams_and_a_full_buffer_drops():
    bytes_per_s = 10_000.0
    core = LinkCore(Impairment(delay_ms=0, bandwidth_bytes_per_s=bytes_per_s), CLEAN, np.random.default_rng(0))
    got = run(core, UP, 1000, period_us=0, size=100)   # a burst of 100 kB at once: 10 s of air time
    gaps_us = np.diff([t for t, _ in got])
    assert np.allclose(gaps_us, 100 / bytes_per_s * 1e6, atol=1)
    assert len(got) == pytest.approx(MAX_BACKLOG_S * bytes_per_s / 100, abs=2)
    assert core.counts(UP).overflowed == 1000 - len(got)


@pytest.mark.parametrize("bad", [
    Impairment(drop_pct=101), Impairment(delay_ms=-1), Impairment(jitter_ms=float("nan")),
    Impairment(bandwidth_bytes_per_s=0.0), Impairment(duplicate_pct=-5),
])
def test_impossible_impairments_are_refused_with_the_reason(bad):
    with pytest.raises(ValueError, match="uplink"):
        LinkCore(bad, CLEAN, np.random.default_rng(0))


def test_an_outage_loses_everything_both_ways_while_it_lasts_and_counts_it():
    core = LinkCore(CLEAN, CLEAN, np.random.default_rng(5))
    core.cut(30_000, 60_000)  # datagrams 30-59 of each direction, 1 ms apart
    up, down = run(core, UP, 100), run(core, DOWN, 100)
    kept = [n for n in range(100) if not 30 <= n < 60]
    assert [n for _, n in up] == kept and [n for _, n in down] == kept
    assert core.counts(UP).cut == core.counts(DOWN).cut == 30 and core.counts(UP).dropped == 0


@pytest.mark.parametrize("text", ["5", "a,b", "-1,5", "5,0", "nan,3", "1,2,3"])
def test_a_bad_link_outage_is_a_users_mistake(text):
    with pytest.raises(argparse.ArgumentTypeError, match="AT,FOR|AT must"):
        Outage.parse(text)
