"""MAVProxy 1.8 `wp load` of a QGC WPL 110 file into the real autopilot, then `wp list` / `wp save` give it back."""

import pathlib
import subprocess
import sys
import threading
import time

import pytest

from gcs.mission.wpl_file import read_wpl
from tests.autopilot_process import running_autopilot
from tests.conftest import SHIPPED_MAPS_DIR

INSTANCE = 26
OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
START = (5.0, 5.0, 1.5)
MAVPROXY = pathlib.Path(sys.executable).parent / "mavproxy.py"
WAYPOINTS = """QGC WPL 110
0\t1\t3\t22\t0.000000\t0.000000\t0.000000\t0.000000\t47.397742\t8.545594\t2.500000\t1
1\t0\t2\t178\t1.000000\t2.000000\t-1.000000\t0.000000\t0.000000\t0.000000\t0.000000\t1
2\t0\t3\t16\t0.000000\t0.500000\t0.000000\t0.000000\t47.397800\t8.545650\t3.000000\t1
3\t0\t2\t178\t1.000000\t1.500000\t-1.000000\t0.000000\t0.000000\t0.000000\t0.000000\t1
4\t0\t3\t16\t2.000000\t0.500000\t0.000000\t90.000000\t47.397850\t8.545600\t3.500000\t1
5\t0\t3\t21\t0.000000\t0.000000\t0.000000\t0.000000\t47.397850\t8.545600\t0.000000\t1
"""

pytestmark = [pytest.mark.compat, pytest.mark.instances(INSTANCE)]


class MavProxy:
    """MAVProxy on the API link, driven through its interactive shell on stdin."""

    def __init__(self, port: int, cwd: pathlib.Path) -> None:
        self.output: list[str] = []
        self._proc = subprocess.Popen(
            [str(MAVPROXY), f"--master=udpin:127.0.0.1:{port}", "--no-state"], cwd=cwd,
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self._proc.stdout:
            self.output.append(line)

    def wait_for(self, text: str, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if any(text in line for line in self.output):
                return
            time.sleep(0.1)
        raise AssertionError(f"MAVProxy never printed {text!r}:\n{''.join(self.output[-30:])}")

    def send(self, command: str) -> None:
        self._proc.stdin.write(command + "\n")
        self._proc.stdin.flush()

    def close(self) -> None:
        self._proc.terminate()
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()


def test_mavproxy_wp_load_then_wp_list_shows_the_same_items(tmp_path):
    (tmp_path / "mission.txt").write_text(WAYPOINTS)
    # Real time, as PX4 SITL runs: MAVProxy's waypoint module keeps wall-clock time, and at 5x the server's 5 s
    # transfer timeout was 1 s of wall time, which MAVProxy on a loaded machine overran ("Mission download
    # timed out", then its own re-request). Nothing flies here, so real time costs nothing.
    with running_autopilot(INSTANCE, OPEN_MAP, START, speedup=1) as ap:
        mavproxy = MavProxy(ap.api_client_port, tmp_path)
        try:
            mavproxy.wait_for("online system", 60)
            mavproxy.send("wp load mission.txt")
            mavproxy.wait_for("Sent all 6 waypoints", 30)
            mavproxy.send("wp list")
            mavproxy.wait_for("Requesting 6 waypoints", 30)
            mavproxy.wait_for("21 3 47.3978", 30)
            mavproxy.send("wp save listed.txt")
            mavproxy.wait_for("Saved 6 waypoints", 30)
        finally:
            mavproxy.close()
    assert not any("ERR" in line or "timed out" in line for line in mavproxy.output), "".join(mavproxy.output)
    loaded, listed = read_wpl(tmp_path / "mission.txt"), read_wpl(tmp_path / "listed.txt")
    assert len(listed) == len(loaded) == 6
    for a, b in zip(loaded, listed, strict=True):
        assert (a.seq, a.frame, a.command, a.current, a.autocontinue) == (
            b.seq,
            b.frame,
            b.command,
            b.current,
            b.autocontinue,
        )
        assert (a.param1, a.param2, a.param3, a.param4) == pytest.approx((b.param1, b.param2, b.param3, b.param4))
        assert abs(a.x - b.x) <= 2 and abs(a.y - b.y) <= 2 and a.z == pytest.approx(b.z, abs=1e-5)
