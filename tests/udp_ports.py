"""The UDP ports a sitl or compat test uses: declared, checked, and turned into the test's xdist group.

    pytestmark = [pytest.mark.sitl, pytest.mark.instances(12)]    # every test of the module starts instance 12
    @pytest.mark.instances(75, ports=(GCS_REMOTE_PORT,))          # one test; it also binds 14550 (a plain `fly`)

Instance I's ports are `px4_ports(I)` and mavsdk_server's gRPC port 50000+I. PX4's scheme makes ports meet
across instances (instance I's API client port 14540+I is instance I-40's API port; 14540+10 is the GCS port
14550), so at collection every test gets the xdist group of the tests its ports meet, and
`pytest -n N --dist loadgroup` (`make test`) runs tests that share a port on one worker, one after another.

Three checks keep that true. The test helpers that start an autopilot or a ground station call
`claim_instance` / `claim_port`, which fail a test that uses an instance or port it did not declare (also in
a serial run). Running the suite in parallel with any other `--dist` mode is a usage error. And while a test
runs, its worker holds a lock on each declared port, so a test that meets a held port fails, naming the port.
A parallel run that selects a test marked `alone` (wall-clock throughput) is a usage error too.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

import pytest

from sim.mavlink import px4_ports

GRPC_PORT_BASE = 50000
"""mavsdk_server's gRPC port is this plus the instance (tests/compat/px4_example_flow.py), so no two tests share one."""
PARALLEL_DIST = "loadgroup"

_running: list[tuple[str, frozenset[int]]] = []
"""The running test's node id and declared ports (empty outside a test: tools/ use the same helpers)."""


def instance_ports(instance: int) -> frozenset[int]:
    ports = px4_ports(instance)
    return frozenset({ports.gcs_bind, ports.api_bind, ports.api_remote, GRPC_PORT_BASE + instance})


def declared_ports(item: pytest.Item) -> frozenset[int]:
    ports: set[int] = set()
    for mark in item.iter_markers("instances"):
        for instance in mark.args:
            ports |= instance_ports(instance)
        ports.update(mark.kwargs.get("ports", ()))
    return frozenset(ports)


def claim_instance(instance: int) -> None:
    """Called by every helper that starts autopilot `instance` (or a ground station flying it)."""
    _claim(instance_ports(instance), f"instance {instance}", f"@pytest.mark.instances({instance})")


def claim_port(port: int) -> None:
    """Called by a helper whose process binds `port` outside any instance's ports (a plain `fly` binds 14550)."""
    _claim(frozenset({port}), f"UDP port {port}", f"@pytest.mark.instances(..., ports=({port},))")


def _claim(ports: frozenset[int], what: str, mark: str) -> None:
    for nodeid, declared in _running:
        if not ports <= declared:
            raise AssertionError(f"{nodeid} uses {what} but does not declare it: add {mark}, so that no test "
                                 f"sharing its ports runs at the same time")


def port_groups(items: Iterable[pytest.Item]) -> dict[str, str]:
    """Node id -> group name, one group per set of tests whose ports meet (directly or through others)."""
    parent: dict[str, str] = {}

    def root(key: str) -> str:
        while parent[key] != key:
            parent[key] = parent[parent[key]]
            key = parent[key]
        return key

    for item in items:
        ports = declared_ports(item)
        if not ports:
            continue
        parent.setdefault(item.nodeid, item.nodeid)
        for port in ports:
            key = f"port {port}"
            parent.setdefault(key, key)
            parent[root(key)] = root(item.nodeid)
    members: dict[str, list[int]] = {}
    for key in parent:
        if key.startswith("port "):
            members.setdefault(root(key), []).append(int(key.removeprefix("port ")))
    return {key: f"udp-{min(members[root(key)])}" for key in parent if not key.startswith("port ")}


def pytest_configure(config: pytest.Config) -> None:
    if getattr(config.option, "numprocesses", None) and config.getoption("dist") != PARALLEL_DIST:
        raise pytest.UsageError(f"run the suite in parallel with --dist {PARALLEL_DIST}: the sitl and compat tests "
                                "that share UDP ports must not run side by side")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    groups = port_groups(items)
    for item in items:
        if item.nodeid in groups:
            item.add_marker(pytest.mark.xdist_group(groups[item.nodeid]))
    if os.environ.get("PYTEST_XDIST_WORKER"):
        # The tiers with processes first, so their long tests start at once and the unit tests fill the end.
        items.sort(key=lambda item: not any(item.iter_markers(name) for name in ("sitl", "compat", "process")))


def pytest_collection_finish(session: pytest.Session) -> None:
    """After -m and -k have deselected what they do."""
    crowded = [item.nodeid for item in session.items if item.get_closest_marker("alone")]
    if crowded and os.environ.get("PYTEST_XDIST_WORKER"):
        raise pytest.UsageError(f"{crowded[0]} (marked alone) must not run beside other tests: run the "
                                "parallel tests with -m 'not alone' and the alone tests in one process")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item) -> Iterator[None]:
    _running.append((item.nodeid, declared_ports(item)))
    try:
        yield
    finally:
        _running.clear()
        _port_locks.release()


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    _port_locks.hold(declared_ports(item), item.nodeid)


class _PortLocks:
    """Byte locks, one per port, in a file the session's xdist workers share; a port another worker holds
    fails the test that wants it (a grouping that missed a shared port, never a silent collision)."""

    def __init__(self) -> None:
        self._fd = -1

    def hold(self, ports: frozenset[int], nodeid: str) -> None:
        run_id = os.environ.get("PYTEST_XDIST_TESTRUNUID")
        if not run_id or not ports:
            return
        self._fd = os.open(Path(tempfile.gettempdir()) / f"treehop-udp-ports-{run_id}", os.O_RDWR | os.O_CREAT, 0o600)
        for port in sorted(ports):
            try:
                fcntl.lockf(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB, 1, port)
            except BlockingIOError:
                self.release()
                raise AssertionError(f"{nodeid}: UDP port {port} is in use by a test on another worker: tests "
                                     "sharing a port must be in one xdist group") from None

    def release(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)  # closing drops every lock this process holds on the file
            self._fd = -1


_port_locks = _PortLocks()
