"""MAVProxy's console for the compat tests: commands on stdin, every line it prints read by a thread."""

import os
import queue
import re
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

MAVPROXY = Path(sys.executable).with_name("mavproxy.py")


class Console:
    """MAVProxy's console: commands on stdin, every output line collected by a reader thread."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self._proc = proc
        self._lines: queue.Queue[str] = queue.Queue()
        self.transcript: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self._proc.stdout:
            self._lines.put(line.rstrip("\n"))

    def send(self, command: str) -> None:
        self._proc.stdin.write(command + "\n")
        self._proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float = 15.0) -> re.Match:
        deadline = time.monotonic() + timeout_s
        regex = re.compile(pattern)
        while time.monotonic() < deadline:
            try:
                line = self._lines.get(timeout=0.2)
            except queue.Empty:
                continue
            self.transcript.append(f"{time.monotonic():.2f} {line}")
            if match := regex.search(line):
                return match
        raise AssertionError(f"MAVProxy never printed /{pattern}/; it printed:\n" + "\n".join(self.transcript[-40:]))

    def never(self, pattern: str, wait_s: float) -> None:
        """Nothing matching `pattern` is printed for `wait_s` of wall time (a command that must stay unanswered)."""
        deadline = time.monotonic() + wait_s
        regex = re.compile(pattern)
        while (remaining := deadline - time.monotonic()) > 0:
            try:
                line = self._lines.get(timeout=min(0.2, remaining))
            except queue.Empty:
                continue
            self.transcript.append(line)
            assert not regex.search(line), f"MAVProxy printed {line!r}"

    def show_until(self, name: str, value: float, tries: int = 10) -> bool:
        """`param show name` until it prints value (a set is echoed asynchronously)."""
        for _ in range(tries):
            self.send(f"param show {name}")
            if float(self.expect(rf"{name}\s+([-\d.]+)").group(1)) == value:
                return True
            time.sleep(0.3)
        return False


@contextmanager
def mavproxy(master: str, cwd: Path, *options: str) -> Iterator[Console]:
    """MAVProxy on `master` (MAVLink 2, its files in `cwd`), ended when the block ends."""
    proc = subprocess.Popen([sys.executable, str(MAVPROXY), f"--master={master}", "--no-state", *options],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            cwd=cwd, env={**os.environ, "MAVLINK20": "1"})
    try:
        yield Console(proc)
    finally:
        proc.stdin.close()
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
