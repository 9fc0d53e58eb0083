"""Keeps an instance's state folder in step with the running vehicle (the process side of autopilot/state_dir.py).

At start `restore_params`, `restore_mission` and `restore_fence` put back what was stored (not with
--reset-params, which instead writes the defaults over them at the first update); then `update` (every
loop) writes the parameters when the store's version moved, the mission or the fence when an upload or
clear replaced it, and the signing timestamp at least every SIGNING_SAVE_PERIOD_S of wall time (the
specification asks for once a minute); `key_changed` writes a key SETUP_SIGNING installed at once.
MAV_SYS_ID is not stored: it always comes from --instance.
"""

from collections.abc import Callable

from autopilot.mission.fence import Fence, FenceStore, PlanError, fence_item_problem
from autopilot.mission.store import Mission, MissionStore
from autopilot.params import ParamError, ParamStore
from autopilot.state_dir import SigningState, StateDir
from sim.mavlink.signing import SigningClock

SIGNING_SAVE_PERIOD_S = 30.0
_NOT_STORED = frozenset(("MAV_SYS_ID",))


def restore_params(state: StateDir, store: ParamStore) -> None:
    """Apply the stored parameters; a name the table no longer has, or a value it refuses, is reported and skipped."""
    for name, value in state.load_params().items():
        try:
            store.set(name, value)
        except ParamError as exc:
            state.problems.append(f"stored parameter skipped: {exc}")


def restore_mission(state: StateDir, mission: MissionStore) -> None:
    items = state.load_mission()
    if items:
        mission.replace(items)


def restore_fence(state: StateDir, fence: FenceStore) -> None:
    """Put back the stored fence; one this version refuses (an item or the polygons) is reported and not applied."""
    items = state.load_fence()
    problems = [problem[1] for problem in map(fence_item_problem, items) if problem is not None]
    if not problems:
        try:
            fence.replace(items)
        except PlanError as error:
            problems.append(str(error))
    if problems:
        state.problems.append(f"stored fence skipped: {problems[0]}")


class InstanceState:
    """Saves parameters, mission, fence and signing state to one StateDir as they change."""

    def __init__(self, state: StateDir, store: ParamStore, mission: MissionStore, clock: SigningClock,
                 provisioned_key: bytes | None, wall_clock_s: Callable[[], float], reset: bool = False,
                 fence: FenceStore | None = None) -> None:
        """`reset` (--reset-params): the first update writes the running parameters, mission and fence over the
        stored ones, so the folder holds what the vehicle runs with and a later start does not bring the old ones
        back. `fence` None: the fence is not kept."""
        self._state = state
        self._store = store
        self._mission_store = mission
        self._clock = clock
        self._provisioned_key = provisioned_key
        self._wall_clock_s = wall_clock_s
        self._saved_version = store.version - 1 if reset else store.version
        self._saved_mission: Mission | None = None if reset else mission.mission
        self._fence_store = fence
        self._saved_fence: Fence | None = None if reset or fence is None else fence.fence
        self._next_signing_save_s = wall_clock_s()
        self.saves = 0

    def update(self) -> None:
        if self._store.version != self._saved_version:
            self._saved_version = self._store.version
            defaults = {spec.name: spec.default for spec in map(self._store.spec, self._store.names())}
            self._state.save_params({name: value for name, value in self._store.items()
                                     if value != defaults[name] and name not in _NOT_STORED})
            self.saves += 1
        if self._mission_store.mission is not self._saved_mission:
            self._saved_mission = self._mission_store.mission
            self._state.save_mission(self._saved_mission.items)
            self.saves += 1
        if self._fence_store is not None and self._fence_store.fence is not self._saved_fence:
            self._saved_fence = self._fence_store.fence
            self._state.save_fence(self._fence_store.items)
            self.saves += 1
        if self._wall_clock_s() >= self._next_signing_save_s:
            self.save_signing()

    def key_changed(self, key: bytes | None) -> None:
        self._provisioned_key = key
        self.save_signing()

    def save_signing(self) -> None:
        self._next_signing_save_s = self._wall_clock_s() + SIGNING_SAVE_PERIOD_S
        self._state.save_signing(SigningState(self._provisioned_key, self._clock.now()))
