"""Keeps an instance's state folder in step with the running vehicle (the process side of autopilot/state_dir.py).

At start `restore_params`, `restore_mission`, `restore_fence` and `restore_rally` put back what was
stored (not with --reset-params, which instead writes the defaults over them at the first update); then
`update` (every loop) writes the parameters when the store's version moved, the mission, the fence or the
rally points when an upload or clear replaced them, and the signing timestamp at least every
SIGNING_SAVE_PERIOD_S of wall time (the specification asks for once a minute); `key_changed` writes a key
SETUP_SIGNING installed at once. MAV_SYS_ID is not stored: it always comes from --instance.
"""

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from autopilot.mission.fence import FenceStore, PlanError, RallyStore, fence_item_problem, rally_item_problem
from autopilot.mission.store import Mission, MissionStore
from autopilot.params import ParamError, ParamStore
from autopilot.state_dir import SigningState, StateDir
from sim.mavlink import MavMissionResult, MissionItem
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
    _restore_items(state, "fence", state.load_fence(), fence_item_problem, fence.replace)


def restore_rally(state: StateDir, rally: RallyStore) -> None:
    """Put back the stored rally points; one this version refuses is reported and none is applied."""
    _restore_items(state, "rally points", state.load_rally(), rally_item_problem, rally.replace)


def _restore_items(state: StateDir, what: str, items: tuple[MissionItem, ...],
                   item_problem: Callable[[MissionItem], tuple[MavMissionResult, str] | None],
                   replace: Callable[[tuple[MissionItem, ...]], None]) -> None:
    """Apply stored items as an upload would: each checked as it arrives, then the whole."""
    problems = [problem[1] for problem in map(item_problem, items) if problem is not None]
    if not problems:
        try:
            replace(items)
        except PlanError as error:
            problems.append(str(error))
    if problems:
        state.problems.append(f"stored {what} skipped: {problems[0]}")


class _ItemStore(Protocol):
    @property
    def items(self) -> tuple[MissionItem, ...]: ...


@dataclass
class _KeptItems:
    """A store of uploaded items (fence, rally points), saved whole when an upload or a clear replaced them."""

    store: _ItemStore
    save: Callable[[tuple[MissionItem, ...]], None]
    saved: tuple[MissionItem, ...] | None
    """The items last saved (a replacement is a new tuple); None writes them at the next update."""


class InstanceState:
    """Saves parameters, mission, fence, rally points and signing state to one StateDir as they change."""

    def __init__(self, state: StateDir, store: ParamStore, mission: MissionStore, clock: SigningClock,
                 provisioned_key: bytes | None, wall_clock_s: Callable[[], float], reset: bool = False,
                 fence: FenceStore | None = None, rally: RallyStore | None = None) -> None:
        """`reset` (--reset-params): the first update writes the running parameters, mission, fence and rally
        points over the stored ones, so the folder holds what the vehicle runs with and a later start does not
        bring the old ones back. `fence` or `rally` None: that one is not kept."""
        self._state = state
        self._store = store
        self._mission_store = mission
        self._clock = clock
        self._provisioned_key = provisioned_key
        self._wall_clock_s = wall_clock_s
        self._saved_version = store.version - 1 if reset else store.version
        self._saved_mission: Mission | None = None if reset else mission.mission
        stores: list[tuple[_ItemStore | None, Callable[[tuple[MissionItem, ...]], None]]] = [
            (fence, state.save_fence), (rally, state.save_rally)]
        self._kept = [_KeptItems(kept, save, None if reset else kept.items)
                      for kept, save in stores if kept is not None]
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
        for kept in self._kept:
            items = kept.store.items
            if items is not kept.saved:
                kept.saved = items
                kept.save(items)
                self.saves += 1
        if self._wall_clock_s() >= self._next_signing_save_s:
            self.save_signing()

    def key_changed(self, key: bytes | None) -> None:
        self._provisioned_key = key
        self.save_signing()

    def save_signing(self) -> None:
        self._next_signing_save_s = self._wall_clock_s() + SIGNING_SAVE_PERIOD_S
        self._state.save_signing(SigningState(self._provisioned_key, self._clock.now()))
