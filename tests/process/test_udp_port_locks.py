"""The suite's guard against a mis-grouped parallel run: a port another xdist worker holds fails the test."""

import subprocess
import sys

import pytest

from tests import udp_ports

pytestmark = pytest.mark.process


def test_a_port_another_worker_holds_fails_the_test_that_wants_it(monkeypatch, tmp_path) -> None:
    monkeypatch.setenv("PYTEST_XDIST_TESTRUNUID", "unit")
    monkeypatch.setattr(udp_ports.tempfile, "gettempdir", lambda: str(tmp_path))
    other_worker = subprocess.Popen([sys.executable, "-c", HOLD_PORT_14583, str(tmp_path / "treehop-udp-ports-unit")],
                                    stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        assert other_worker.stdout.readline() == b"held\n"
        locks = udp_ports._PortLocks()
        locks.hold(udp_ports.instance_ports(4), "b")  # 14584...: free
        locks.release()
        with pytest.raises(AssertionError, match="b: UDP port 14583 is in use by a test on another worker"):
            locks.hold(udp_ports.instance_ports(43), "b")  # 14583 is instance 43's API client port
    finally:
        other_worker.communicate(b"done\n", timeout=10)


HOLD_PORT_14583 = """
import fcntl, os, sys
fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT, 0o600)
fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB, 1, 14583)
print("held", flush=True)
sys.stdin.readline()
"""
