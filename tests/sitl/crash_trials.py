"""Scenario 24, crash consistency: the autopilot is killed with SIGKILL at a random moment while a writer
changes its parameters, its mission and its signing key over the wire as fast as it answers.

    series = CrashSeries(instance, state_dir, seed)
    for _ in range(trials):
        series.trial()          # start from the folder (checked over the wire), write, kill -9, check the folder
    series.reset()              # --reset-params: starts clean and leaves the defaults in the folder
    series.interrupted_writes   # kills that left a temporary file: they landed inside a write

After every kill the folder must hold, for each part, a state the vehicle really held: the parameters
as they were before or after one of the PARAM_SETs sent, one of the missions sent whole (or the one
it started with), a key that was provisioned (or none); never a mix, never a file that fails its
check. The next start must run with exactly that (read back over the wire: the two parameters, the
mission downloaded item by item, heartbeats signed with the stored key).
"""

import os
import random
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from autopilot.params import ParamStore
from autopilot.state_dir import StateDir
from sim.clock import SPEEDUP_MAX
from sim.geodesy import DEFAULT_HOME
from sim.mavlink import MavCmd, MavFrame, MavMissionResult, MavParamType, MissionItem, mavlink
from sim.mavlink.signing import signature, signed_frame, signing_timestamp
from tests.autopilot_process import AutopilotProcess, start_autopilot
from tests.sitl.signing_client import CLIENT_COMPONENT, CLIENT_SYSTEM, RawClient

PARAM_A, PARAM_B = "MC_ORBIT_RAD_MAX", "RTL_RETURN_ALT"
"""Written in this order with values from one generation number; both ranges hold thousands of exact float32 values."""
KILL_AFTER_S = (0.02, 0.5)
"""The kill lands uniformly in this much wall time after the writer starts."""
REPLY_TIMEOUT_S = 2.0
_DEFAULTS = ParamStore.default()


def param_values(generation: int) -> tuple[float, float]:
    return 1.0 + generation, generation / 16.0


def mission_of(generation: int) -> tuple[MissionItem, ...]:
    """1 to 4 waypoints near home; the generation in each hold time, so two missions never look alike."""
    lat_e7, lon_e7 = round(DEFAULT_HOME[0] * 1e7), round(DEFAULT_HOME[1] * 1e7)
    return tuple(MissionItem(i, MavFrame.GLOBAL_RELATIVE_ALT_INT, MavCmd.NAV_WAYPOINT, int(i == 0), 1,
                             float(generation), 0.0, 0.0, float("nan"), lat_e7 + 20 * i, lon_e7, 3.0)
                 for i in range(1 + generation % 4))


def key_of(generation: int) -> bytes:
    return bytes([generation % 255 + 1]) * 32


class AutopilotKilledError(Exception):
    """The autopilot died (the kill landed) while the writer waited for an answer."""


@dataclass
class FolderState:
    """What one part after another held, as read from the folder or over the wire."""

    params: tuple[float, float]
    mission: tuple[tuple, ...]
    key: bytes | None

    @classmethod
    def defaults(cls) -> "FolderState":
        return cls((_DEFAULTS.get(PARAM_A), _DEFAULTS.get(PARAM_B)), (), None)

    @classmethod
    def read(cls, path: Path) -> "FolderState":
        """The folder as the autopilot loads it; a part that fails its check is a failure, not a default."""
        folder = StateDir(path)
        stored = folder.load_params()
        params = (stored.get(PARAM_A, _DEFAULTS.get(PARAM_A)), stored.get(PARAM_B, _DEFAULTS.get(PARAM_B)))
        state = cls(params, tuple(item.wire_fields() for item in folder.load_mission()), folder.load_signing().key)
        assert not folder.problems, f"the state folder after a kill: {folder.problems}"
        return state


@dataclass
class Candidates:
    """Every state each part may hold after the kill: where it started, and each change the writer sent."""

    params: list[tuple[float, float]]
    missions: list[tuple[tuple, ...]]
    keys: list[bytes | None]

    def check(self, found: FolderState) -> None:
        assert found.params in self.params, f"parameters {found.params}: a state the vehicle never held"
        assert found.mission in self.missions, f"a mission of {len(found.mission)} items that was never sent whole"
        assert found.key in self.keys, "a key that was never provisioned"


@dataclass
class TrialOutcome:
    params_changed: bool
    mission_changed: bool
    key_changed: bool
    writes_sent: int
    interrupted_write: bool


class Writer:
    """Changes parameters, the mission and the key as fast as the vehicle answers, until it is killed."""

    def __init__(self, client: RawClient, ap: AutopilotProcess, rng: random.Random, start: FolderState,
                 generation: int) -> None:
        self.client, self.ap, self.rng = client, ap, rng
        self.generation = generation
        self.candidates = Candidates([start.params], [start.mission], [start.key])
        self._params = start.params
        self.sent = 0

    def run(self) -> None:
        try:
            while True:
                self.generation += 1
                self.rng.choices((self._write_params, self._upload_mission, self._provision_key), (5, 4, 1))[0]()
        except AutopilotKilledError:
            pass

    def _write_params(self) -> None:
        a, b = param_values(self.generation)
        for name, value in ((PARAM_A, a), (PARAM_B, b)):
            self._params = (value, self._params[1]) if name == PARAM_A else (self._params[0], value)
            self.candidates.params.append(self._params)
            self._send(mavlink.MAVLink_param_set_message(self.ap.system_id, 1, name.encode(), value,
                                                         MavParamType.REAL32))
            self._wait(lambda m, n=name, v=value: m.get_type() == "PARAM_VALUE" and m.param_id == n and
                       m.param_value == v, f"the echo of {name}")

    def _upload_mission(self) -> None:
        items = mission_of(self.generation)
        self._send(mavlink.MAVLink_mission_count_message(self.ap.system_id, 1, len(items), 0))
        while True:
            reply = self._wait(lambda m: m.get_type() in ("MISSION_REQUEST_INT", "MISSION_ACK"), "the upload")
            if reply.get_type() == "MISSION_ACK":
                assert reply.type == MavMissionResult.ACCEPTED, f"upload refused: {reply}"
                return
            if reply.seq == len(items) - 1:
                self.candidates.missions.append(tuple(item.wire_fields() for item in items))
            self._send(items[reply.seq].to_message(self.ap.system_id, 1))

    def _provision_key(self) -> None:
        key = key_of(self.generation)
        self.candidates.keys.append(key)
        self._send(mavlink.MAVLink_setup_signing_message(self.ap.system_id, 1, key, signing_timestamp(time.time())))
        self._wait(lambda m: m.get_type() == "STATUSTEXT" and "new key set" in m.text, "the new key")

    def _send(self, msg: mavlink.MAVLink_message) -> None:
        self.sent += 1
        self.client.send(msg.pack(mavlink.MAVLink(None, srcSystem=CLIENT_SYSTEM, srcComponent=CLIENT_COMPONENT)))

    def _wait(self, accept, what: str):
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        while time.monotonic() < deadline:
            if self.ap.proc.poll() is not None:
                raise AutopilotKilledError
            for msg in self.client.messages(0.01):
                if accept(msg):
                    return msg
        if self.ap.proc.poll() is not None:
            raise AutopilotKilledError
        raise AssertionError(f"no answer for {what} within {REPLY_TIMEOUT_S} s from a live autopilot")


@dataclass
class CrashSeries:
    """Trials on one state folder, each starting from what the kill before it left."""

    instance: int
    state_dir: Path
    seed: int
    generation: int = 0
    outcomes: list[TrialOutcome] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.rng = random.Random(self.seed)
        self.expected = FolderState.defaults()

    @property
    def interrupted_writes(self) -> int:
        return sum(outcome.interrupted_write for outcome in self.outcomes)

    def trial(self) -> TrialOutcome:
        ap = self._start()
        client = RawClient(ap)
        try:
            assert running_state(client, ap) == self.expected, "the autopilot did not start from its state folder"
            writer = Writer(client, ap, self.rng, self.expected, self.generation)
            timer = threading.Timer(self.rng.uniform(*KILL_AFTER_S), os.kill, (ap.proc.pid, signal.SIGKILL))
            timer.start()
            writer.run()
            timer.join()
        finally:
            client.close()
            if ap.proc.poll() is None:
                ap.proc.kill()
            ap.proc.wait()
        assert ap.proc.returncode == -signal.SIGKILL, f"the autopilot ended by itself: {ap.stderr()}"
        interrupted = any(p.name.endswith(".tmp") for p in self.state_dir.iterdir())
        found = FolderState.read(self.state_dir)
        writer.candidates.check(found)
        outcome = TrialOutcome(found.params != self.expected.params, found.mission != self.expected.mission,
                               found.key != self.expected.key, writer.sent, interrupted)
        self.outcomes.append(outcome)
        self.expected, self.generation = found, writer.generation
        return outcome

    def reset(self) -> None:
        """--reset-params: defaults and no mission over the wire, then in the folder; the key stays."""
        ap = self._start("--reset-params")
        client = RawClient(ap)
        clean = FolderState(FolderState.defaults().params, (), self.expected.key)
        try:
            assert running_state(client, ap) == clean
        finally:
            client.close()
            ap.stop()
        assert FolderState.read(self.state_dir) == clean

    def _start(self, *extra: str) -> AutopilotProcess:
        return start_autopilot(self.instance, None, None, speedup=SPEEDUP_MAX,
                               extra_args=("--state-dir", str(self.state_dir), *extra))


def running_state(client: RawClient, ap: AutopilotProcess) -> FolderState:
    """What the running autopilot holds: the two parameters, its mission, and the key its heartbeats are signed with."""
    return FolderState((read_param(client, ap, PARAM_A), read_param(client, ap, PARAM_B)),
                       download_mission(client, ap), heartbeat_key(client, ap))


def read_param(client: RawClient, ap: AutopilotProcess, name: str) -> float:
    client.send(_packed(mavlink.MAVLink_param_request_read_message(ap.system_id, 1, name.encode(), -1)))
    msg = client.wait_for(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == name, REPLY_TIMEOUT_S)
    assert msg is not None, f"no PARAM_VALUE for {name}"
    return msg.param_value


def download_mission(client: RawClient, ap: AutopilotProcess) -> tuple[tuple, ...]:
    client.send(_packed(mavlink.MAVLink_mission_request_list_message(ap.system_id, 1, 0)))
    count = client.wait_for(lambda m: m.get_type() == "MISSION_COUNT", REPLY_TIMEOUT_S)
    assert count is not None, "no MISSION_COUNT"
    items = []
    for seq in range(count.count):
        client.send(_packed(mavlink.MAVLink_mission_request_int_message(ap.system_id, 1, seq, 0)))
        item = client.wait_for(lambda m, s=seq: m.get_type() == "MISSION_ITEM_INT" and m.seq == s, REPLY_TIMEOUT_S)
        assert item is not None, f"no MISSION_ITEM_INT {seq}"
        items.append(MissionItem.from_message(item).wire_fields())
    client.send(_packed(mavlink.MAVLink_mission_ack_message(ap.system_id, 1, MavMissionResult.ACCEPTED, 0)))
    return tuple(items)


def heartbeat_key(client: RawClient, ap: AutopilotProcess) -> bytes | None:
    """The key the vehicle signs with: None when its heartbeats are unsigned; one of the writer's keys otherwise."""
    heartbeat = client.wait_for(lambda m: m.get_type() == "HEARTBEAT", REPLY_TIMEOUT_S)
    assert heartbeat is not None, "no heartbeat"
    frame = signed_frame(bytes(heartbeat.get_msgbuf()))
    if frame is None:
        return None
    for generation in range(255):
        if signature(key_of(generation), frame.signed_part) == frame.signature:
            return key_of(generation)
    raise AssertionError("heartbeats signed with a key the writer never sent")


def _packed(msg: mavlink.MAVLink_message) -> bytes:
    return msg.pack(mavlink.MAVLink(None, srcSystem=CLIENT_SYSTEM, srcComponent=CLIENT_COMPONENT))
