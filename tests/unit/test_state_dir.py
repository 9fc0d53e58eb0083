"""The state folder (autopilot/state_dir.py, instance_state.py): round trips, atomic replacement, bad files."""

import math

import pytest

from autopilot.instance_state import InstanceState, restore_fence, restore_mission, restore_params, restore_rally
from autopilot.mission.fence import FenceStore, RallyStore
from autopilot.mission.store import MissionStore
from autopilot.params import ParamStore
from autopilot.state_dir import (
    FENCE_FILE,
    MISSION_FILE,
    PARAMS_FILE,
    RALLY_FILE,
    SIGNING_FILE,
    SigningState,
    StateDir,
    atomic_write,
)
from sim.mavlink import MavCmd, MavFrame, MavMissionType, MissionItem
from sim.mavlink.signing import SigningClock

pytestmark = pytest.mark.unit


def items(n: int) -> tuple[MissionItem, ...]:
    return tuple(MissionItem(i, MavFrame.GLOBAL_RELATIVE_ALT_INT, MavCmd.NAV_WAYPOINT, int(i == 0), 1, 0.1 * i,
                             math.nan, -0.0, 1e-30, 473977420 + i, 85455940 - i, 2.5 + i / 3) for i in range(n))


def fence_items(vertices: int = 4) -> tuple[MissionItem, ...]:
    """An inclusion polygon and an exclusion circle, as QGC uploads them."""
    polygon = tuple(MissionItem(i, MavFrame.GLOBAL, MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, 0, 1,
                                float(vertices), 0.0, 0.0, 0.0, 473977420 + (i % 2) * 1000,
                                85455940 + (i // 2) * 1000, 0.0, MavMissionType.FENCE) for i in range(vertices))
    circle = MissionItem(vertices, MavFrame.GLOBAL, MavCmd.NAV_FENCE_CIRCLE_EXCLUSION, 0, 1, 12.5, 0.0, 0.0, 0.0,
                         473977900, 85456000, 0.0, MavMissionType.FENCE)
    return (*polygon, circle)


def rally_items(frame: MavFrame = MavFrame.GLOBAL_RELATIVE_ALT) -> tuple[MissionItem, ...]:
    """Two safe points, as QGC uploads them."""
    return tuple(MissionItem(i, frame, MavCmd.NAV_RALLY_POINT, 0, 1, 0.0, 0.0, 0.0, 0.0, 473977420 + 700 * i,
                             85455940 - 300 * i, 12.0 + i, MavMissionType.RALLY) for i in range(2))


def test_mission_round_trips_bit_for_bit(tmp_path) -> None:
    state = StateDir(tmp_path)
    state.save_mission(items(7))
    loaded = state.load_mission()
    assert [i.wire_fields() for i in loaded] == [i.wire_fields() for i in items(7)]
    state.save_mission(())
    assert state.load_mission() == ()


def test_params_and_signing_round_trip(tmp_path) -> None:
    state = StateDir(tmp_path)
    state.save_params({"MPC_XY_CRUISE": 2.25, "NAV_DLL_ACT": 2})
    assert StateDir(tmp_path).load_params() == {"MPC_XY_CRUISE": 2.25, "NAV_DLL_ACT": 2}
    state.save_signing(SigningState(bytes(range(32)), 123456789))
    assert StateDir(tmp_path).load_signing() == SigningState(bytes(range(32)), 123456789)
    assert oct((tmp_path / SIGNING_FILE).stat().st_mode & 0o777) == "0o600"
    state.save_signing(SigningState(None, 5))
    assert StateDir(tmp_path).load_signing() == SigningState(None, 5)


def test_fence_round_trips_and_is_restored_with_its_polygons_and_circles(tmp_path) -> None:
    state = StateDir(tmp_path)
    state.save_fence(fence_items())
    assert [i.wire_fields() for i in StateDir(tmp_path).load_fence()] == [i.wire_fields() for i in fence_items()]
    fence = FenceStore()
    restore_fence(StateDir(tmp_path), fence)
    assert len(fence.fence.polygons) == 1 and len(fence.fence.polygons[0].vertices) == 4
    assert [c.radius_m for c in fence.fence.circles] == [12.5] and not fence.fence.circles[0].inclusion


def test_rally_points_are_saved_when_replaced_and_restored(tmp_path) -> None:
    rally = RallyStore()
    keeper = InstanceState(StateDir(tmp_path), ParamStore.default(), MissionStore(), SigningClock(lambda: 1.5e9), None,
                           lambda: 0.0, rally=rally)
    keeper.update()
    assert keeper.saves == 0 and not (tmp_path / RALLY_FILE).exists()
    rally.replace(rally_items())
    keeper.update()
    keeper.update()
    assert keeper.saves == 1
    fresh = RallyStore()
    restore_rally(StateDir(tmp_path), fresh)
    assert [i.wire_fields() for i in fresh.items] == [i.wire_fields() for i in rally_items()]
    assert fresh.points == rally.points
    rally.clear()
    keeper.update()
    assert keeper.saves == 2 and StateDir(tmp_path).load_rally() == ()


def test_a_stored_rally_point_this_version_refuses_is_reported_and_none_applied(tmp_path) -> None:
    state = StateDir(tmp_path)
    state.save_rally(rally_items(MavFrame.LOCAL_NED))  # a local frame: refused at upload
    rally = RallyStore()
    restore_rally(state, rally)
    assert rally.items == () and len(state.problems) == 1
    assert state.problems[0].startswith("stored rally points skipped: Rally: item 0 needs a global frame")


def test_a_stored_fence_this_version_refuses_is_reported_and_not_applied(tmp_path) -> None:
    state = StateDir(tmp_path)
    state.save_fence(fence_items(vertices=2))  # a two-vertex polygon: refused at upload, so never flown
    fence = FenceStore()
    restore_fence(state, fence)
    assert fence.items == () and len(state.problems) == 1 and "too few vertices" in state.problems[0]


@pytest.mark.parametrize("name, content", [(PARAMS_FILE, b"{not json"), (PARAMS_FILE, b'{"params": {"A": "x"}}'),
                                           (MISSION_FILE, b"THM1\x05\x00\x00\x00junk"), (SIGNING_FILE, b"short"),
                                           (FENCE_FILE, b"THM1\x00\x00\x00\x00\x00\x00\x00\x00"),
                                           (RALLY_FILE, b"THF1\x00\x00\x00\x00\x00\x00\x00\x00")])
def test_a_bad_file_is_set_aside_and_reported(tmp_path, name: str, content: bytes) -> None:
    (tmp_path / name).write_bytes(content)
    state = StateDir(tmp_path)
    assert not state.load_params() and not state.load_mission() and state.load_signing().key is None
    assert not state.load_fence() and not state.load_rally()
    assert (tmp_path / f"{name}.bad").read_bytes() == content and not (tmp_path / name).exists()
    assert len(state.problems) == 1 and name in state.problems[0]


def test_a_flipped_mission_byte_fails_the_crc(tmp_path) -> None:
    state = StateDir(tmp_path)
    state.save_mission(items(3))
    data = bytearray((tmp_path / MISSION_FILE).read_bytes())
    data[20] ^= 1
    (tmp_path / MISSION_FILE).write_bytes(bytes(data))
    assert state.load_mission() == ()


def test_atomic_write_leaves_no_temporary(tmp_path) -> None:
    atomic_write(tmp_path / "f", b"old")
    atomic_write(tmp_path / "f", b"new")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"] and (tmp_path / "f").read_bytes() == b"new"


def test_instance_state_saves_changes_and_restores_them(tmp_path) -> None:
    state = StateDir(tmp_path)
    store, mission = ParamStore.default(), MissionStore()
    wall = [0.0]
    clock = SigningClock(lambda: 1.5e9)
    fence = FenceStore()
    keeper = InstanceState(state, store, mission, clock, None, lambda: wall[0], fence=fence)
    keeper.update()  # the first call writes the signing timestamp
    assert StateDir(tmp_path).load_signing().timestamp == clock.now()
    store.set("MAV_SYS_ID", 7)
    store.set("MPC_XY_CRUISE", 2.0)
    mission.replace(items(4))
    fence.replace(fence_items())
    keeper.update()
    assert keeper.saves == 3
    keeper.update()
    assert keeper.saves == 3  # nothing changed
    fresh_fence = FenceStore()
    restore_fence(StateDir(tmp_path), fresh_fence)
    assert [i.wire_fields() for i in fresh_fence.items] == [i.wire_fields() for i in fence_items()]
    fence.clear()
    keeper.update()
    assert keeper.saves == 4 and StateDir(tmp_path).load_fence() == ()
    fresh_store, fresh_mission = ParamStore.default(), MissionStore()
    restore_params(StateDir(tmp_path), fresh_store)
    restore_mission(StateDir(tmp_path), fresh_mission)
    assert fresh_store.get("MPC_XY_CRUISE") == 2.0 and fresh_store.get("MAV_SYS_ID") == 1
    assert [i.wire_fields() for i in fresh_mission.mission.items] == [i.wire_fields() for i in items(4)]
    assert fresh_mission.mission.opaque_id == mission.mission.opaque_id
    stamp = clock.next_outgoing()
    wall[0] = 29.0
    keeper.update()
    assert StateDir(tmp_path).load_signing().timestamp < stamp
    wall[0] = 31.0  # at least every 30 s of wall time
    keeper.update()
    assert StateDir(tmp_path).load_signing().timestamp >= stamp


def test_a_stored_parameter_the_table_refuses_is_skipped(tmp_path) -> None:
    state = StateDir(tmp_path)
    state.save_params({"NO_SUCH_PARAM": 1, "MPC_XY_CRUISE": 1e9, "NAV_DLL_ACT": 1})
    store = ParamStore.default()
    restore_params(state, store)
    assert store.get("NAV_DLL_ACT") == 1 and len(state.problems) == 2


def test_reset_writes_the_defaults_over_the_stored_state(tmp_path) -> None:
    state = StateDir(tmp_path)
    state.save_params({"MPC_XY_CRUISE": 2.0})
    state.save_mission(items(3))
    state.save_fence(fence_items())
    state.save_rally(rally_items())
    keeper = InstanceState(state, ParamStore.default(), MissionStore(), SigningClock(lambda: 1.5e9), None,
                           lambda: 0.0, reset=True, fence=FenceStore(), rally=RallyStore())
    keeper.update()
    assert keeper.saves == 4
    assert StateDir(tmp_path).load_params() == {} and StateDir(tmp_path).load_mission() == ()
    assert StateDir(tmp_path).load_fence() == () and StateDir(tmp_path).load_rally() == ()
