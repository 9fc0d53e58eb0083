"""The state folder (autopilot/state_dir.py, instance_state.py): round trips, atomic replacement, bad files."""

import math

import pytest

from autopilot.instance_state import InstanceState, restore_mission, restore_params
from autopilot.mission.store import MissionStore
from autopilot.params import ParamStore
from autopilot.state_dir import MISSION_FILE, PARAMS_FILE, SIGNING_FILE, SigningState, StateDir, atomic_write
from sim.mavlink import MavCmd, MavFrame, MissionItem
from sim.mavlink.signing import SigningClock

pytestmark = pytest.mark.unit


def items(n: int) -> tuple[MissionItem, ...]:
    return tuple(MissionItem(i, MavFrame.GLOBAL_RELATIVE_ALT_INT, MavCmd.NAV_WAYPOINT, int(i == 0), 1, 0.1 * i,
                             math.nan, -0.0, 1e-30, 473977420 + i, 85455940 - i, 2.5 + i / 3) for i in range(n))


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


@pytest.mark.parametrize("name, content", [(PARAMS_FILE, b"{not json"), (PARAMS_FILE, b'{"params": {"A": "x"}}'),
                                           (MISSION_FILE, b"THM1\x05\x00\x00\x00junk"), (SIGNING_FILE, b"short")])
def test_a_bad_file_is_set_aside_and_reported(tmp_path, name: str, content: bytes) -> None:
    (tmp_path / name).write_bytes(content)
    state = StateDir(tmp_path)
    assert not state.load_params() and not state.load_mission() and state.load_signing().key is None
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
    keeper = InstanceState(state, store, mission, clock, None, lambda: wall[0])
    keeper.update()  # the first call writes the signing timestamp
    assert StateDir(tmp_path).load_signing().timestamp == clock.now()
    store.set("MAV_SYS_ID", 7)
    store.set("MPC_XY_CRUISE", 2.0)
    mission.replace(items(4))
    keeper.update()
    assert keeper.saves == 2
    keeper.update()
    assert keeper.saves == 2  # nothing changed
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
    keeper = InstanceState(state, ParamStore.default(), MissionStore(), SigningClock(lambda: 1.5e9), None,
                           lambda: 0.0, reset=True)
    keeper.update()
    assert keeper.saves == 2
    assert StateDir(tmp_path).load_params() == {} and StateDir(tmp_path).load_mission() == ()
