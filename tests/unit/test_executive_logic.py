"""MissionExecutive and MissionReporter logic with a vehicle that follows the reference exactly (no physics)."""

import math

import pytest

from autopilot.mission.geometry import MissionFrames
from autopilot.mission.reports import REACHED_REPEATS, MissionReporter
from autopilot.mission.store import MissionStore
from autopilot.navigator.mission import MissionExecutive
from autopilot.params import ParamStore
from sim.geodesy import DEFAULT_HOME, LocalProjection
from sim.mavlink import MavFrame, MissionItem
from sim.quadrotor import QuadState

pytestmark = pytest.mark.unit

NAN = math.nan
TICK_US = 20_000
AIRBORNE = (0.0, 0.0, -2.0)


def local(seq, command, n=0.0, e=0.0, d=-2.0, p1=0.0, p2=0.0, p4=NAN) -> MissionItem:
    return MissionItem(
        seq, MavFrame.LOCAL_NED, command, int(seq == 0), 1, p1, p2, 0.0, p4, round(n * 1e4), round(e * 1e4), d
    )


def other(seq, command, p1=NAN, p2=NAN) -> MissionItem:
    return MissionItem(seq, MavFrame.MISSION, command, int(seq == 0), 1, p1, p2, -1.0, 0.0, 0, 0, NAN)


def state_at(pos, vel=(0.0, 0.0, 0.0), time_us=0) -> QuadState:
    return QuadState(
        time_us, tuple(pos), tuple(vel), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.5,) * 4
    )


class Follower:
    """Runs the executive at 50 Hz with a vehicle that is wherever the last setpoint put it."""

    def __init__(self, items, start=AIRBORNE) -> None:
        self.params = ParamStore.default()
        self.store = MissionStore()
        self.store.replace(tuple(items))
        self.executive = MissionExecutive(
            self.store, MissionFrames(LocalProjection(*DEFAULT_HOME), DEFAULT_HOME[2]), self.params
        )
        self.reporter = MissionReporter(self.store, self.executive)
        self.now_us, self.pos, self.vel = 0, start, (0.0, 0.0, 0.0)
        self.reached: list[int] = []
        self.speeds: list[float] = []

    def run(self, seconds: float, frozen: bool = False, report: bool = False) -> list:
        """Fly for `seconds`; with `report`, the reporter's messages are returned instead of collecting
        reached items."""
        messages = []
        for _ in range(int(seconds * 1e6 / TICK_US)):
            sp = self.executive.setpoint(state_at(self.pos, self.vel, self.now_us), self.now_us, landed=False)
            if not frozen:
                self.pos = tuple(p if not math.isnan(p) else q + v * TICK_US * 1e-6
                                 for p, q, v in zip(sp.pos_ned_m, self.pos, sp.vel_ned_mps, strict=True))
                self.vel = tuple(0.0 if math.isnan(v) else v for v in sp.vel_ned_mps)
            self.speeds.append(math.hypot(*self.vel))
            if report:
                messages += self.reporter.tick(self.now_us, True)
            else:
                self.reached += self.executive.pop_reached()
            self.now_us += TICK_US
        return messages


def test_a_do_change_speed_sets_the_speed_of_the_legs_after_it():
    f = Follower([local(0, 16), other(1, 178, 1.0, 3.0), local(2, 16, n=30.0), local(3, 16, n=60.0)])
    f.run(12.0)
    assert max(f.speeds) == pytest.approx(3.0, abs=0.05)
    f.run(20.0)
    assert f.reached == [0, 1, 2, 3] and f.executive.complete


def test_a_hold_time_is_spent_at_the_waypoint_before_it_is_reached():
    f = Follower([local(0, 16, p1=2.0)])
    f.run(1.5)
    assert f.reached == [] and math.dist(f.pos, AIRBORNE) < 1e-6
    f.run(1.0)
    assert f.reached == [0]


@pytest.mark.parametrize("command", [19, 93])
def test_loiter_time_and_delay_wait_their_seconds(command):
    wait = local(1, 19, n=2.0, p1=3.0) if command == 19 else other(1, 93, 3.0)
    f = Follower([local(0, 16), wait, local(2, 16, n=5.0)])
    f.run(1.0)
    assert f.reached == [0]
    f.run(1.0)
    assert f.reached == [0]
    f.run(10.0)
    assert f.reached == [0, 1, 2]


def test_return_to_launch_item_asks_the_vehicle_for_rtl():
    f = Follower([local(0, 16), local(1, 16, n=3.0), other(2, 20)])
    f.run(10.0)
    assert f.reached == [0, 1, 2] and f.executive.complete and f.executive.wants_rtl


def test_takeoff_climbs_straight_up_from_where_the_vehicle_stands():
    takeoff = MissionItem(0, 6, 22, 1, 1, NAN, NAN, NAN, NAN, 0, 0, 3.0)
    f = Follower([takeoff], start=(4.0, -1.0, -0.25))
    f.run(5.0)
    assert f.reached == [0]
    assert f.pos == pytest.approx((4.0, -1.0, -3.0), abs=1e-6)


def test_a_paused_mission_resumes_from_the_vehicle_towards_the_current_item():
    f = Follower([local(0, 16), local(1, 16, n=20.0), local(2, 16, n=20.0, e=10.0)])
    f.run(4.0)
    assert f.store.current_seq == 1
    f.now_us += 5_000_000  # another mode flew for a while
    f.pos = (5.0, 5.0, -3.0)
    f.run(0.02)
    assert math.dist(f.pos, (5.0, 5.0, -3.0)) < 0.01
    f.run(30.0)
    assert f.reached == [0, 1, 2] and math.dist(f.pos, (20.0, 10.0, -2.0)) < 1e-6


def test_a_new_current_item_or_a_new_mission_takes_effect_while_flying():
    f = Follower([local(0, 16), local(1, 16, n=30.0), local(2, 16, e=-30.0)])
    f.run(3.0)
    assert f.store.set_current(2)
    f.run(30.0)
    assert 1 not in f.reached and f.reached[-1] == 2 and math.dist(f.pos, (0.0, -30.0, -2.0)) < 1e-6
    f.store.replace((local(0, 16, n=4.0, e=4.0),))
    f.run(20.0)
    assert math.dist(f.pos, (4.0, 4.0, -2.0)) < 1e-6 and f.executive.complete


def test_the_reference_waits_for_a_vehicle_that_falls_behind():
    f = Follower([local(0, 16), local(1, 16, n=50.0)])
    f.run(0.1)
    f.run(10.0, frozen=True)
    sp = f.executive.setpoint(state_at(f.pos, time_us=f.now_us), f.now_us, landed=False)
    assert math.dist(sp.pos_ned_m, f.pos) == pytest.approx(2 * f.params.get("MPC_XY_ERR_MAX"), abs=0.1)


def test_reached_items_are_repeated_every_second_even_while_the_next_ones_come_faster():
    f = Follower([local(seq, 16, n=0.5 * seq) for seq in range(40)])
    sent = [m.seq for m in f.run(20.0, report=True) if m.get_type() == "MISSION_ITEM_REACHED"]
    assert sorted(set(sent)) == list(range(40))
    before_the_last = sent[: sent.index(39)]
    assert before_the_last.count(0) >= 2  # the first item's repeats did not wait for the mission's end
    assert all(sent.count(seq) <= 1 + REACHED_REPEATS for seq in range(40))


def test_mission_state_follows_the_flight():
    f = Follower([local(0, 16), local(1, 16, n=3.0)])
    ex = f.executive
    assert ex.mission_state(False) == 2 and ex.engage_refusal(0) is None
    f.run(1.0)
    assert ex.mission_state(True) == 3 and ex.engaged(f.now_us - TICK_US)
    assert ex.mission_state(False) == 4 and not ex.engaged(f.now_us + 1_000_000)
    f.run(10.0)
    assert ex.mission_state(True) == 5
    f.store.clear()
    assert ex.mission_state(True) == 1 and ex.engage_refusal(0) == "no mission uploaded"


def test_reports_send_mission_current_on_change_and_repeat_every_reached_item():
    f = Follower([local(0, 16), local(1, 16, n=2.0)])
    out = f.reporter.tick(0, False)
    assert [m.get_type() for m in out] == ["MISSION_CURRENT"] and (out[0].total, out[0].mission_state) == (2, 2)
    assert f.reporter.tick(1, False) == []
    msgs = f.run(10.0, report=True)
    reached = [m.seq for m in msgs if m.get_type() == "MISSION_ITEM_REACHED"]
    assert list(dict.fromkeys(reached)) == [0, 1] and reached.count(0) >= 2  # 0 repeated until 1 came
    current = [m for m in msgs if m.get_type() == "MISSION_CURRENT"]
    assert [(m.seq, m.mission_state, m.mission_mode) for m in current] == [(1, 3, 1), (1, 5, 1)]
    repeats = [m.seq for t in range(1, 15) for m in f.reporter.tick(f.now_us + t * 1_000_000, True)
               if m.get_type() == "MISSION_ITEM_REACHED"]
    assert [(reached + repeats).count(seq) for seq in (0, 1)] == [1 + REACHED_REPEATS] * 2  # each, not the last only
    f.store.clear()
    assert f.reporter.current(False).total == 65535
