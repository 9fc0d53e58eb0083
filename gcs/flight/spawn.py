"""`--spawn-autopilot`: run treehop-autopilot as a child process for the flight, and stop it cleanly after.

The child is started by module name (`python -m autopilot`), so the ground station never imports
it; its output goes to autopilot.log in the run folder.
"""

import pathlib
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

from sim.errors import UserError

STOP_TIMEOUT_S = 10.0


@dataclass(frozen=True, slots=True)
class AutopilotLaunch:
    """How to start the autopilot so that it matches the flight."""

    map_path: pathlib.Path
    start_enu_m: tuple[float, float, float]
    instance: int
    speedup: float
    run_dir: pathlib.Path
    recording_id: str
    signing_key: pathlib.Path | None = None

    def argv(self) -> list[str]:
        x, y, z = self.start_enu_m
        return [sys.executable, "-m", "autopilot", "--map", str(self.map_path), "--start", f"{x!r},{y!r},{z!r}",
                "--instance", str(self.instance), "--speedup", repr(self.speedup),
                "--run-dir", str(self.run_dir), "--rerun-recording-id", self.recording_id,
                *(["--signing-key", str(self.signing_key)] if self.signing_key is not None else [])]


class SpawnedAutopilot:
    """The child autopilot process. `check_alive()` turns an early exit into its own error line."""

    def __init__(self, launch: AutopilotLaunch) -> None:
        self._log_path = launch.run_dir / "autopilot.log"
        self._log = self._log_path.open("wb")
        # Its own session, so a Ctrl-C at the terminal reaches only the ground station, which lands
        # the vehicle first and then stops the autopilot itself.
        self.process = subprocess.Popen(launch.argv(), stdin=subprocess.DEVNULL, stdout=self._log,
                                        stderr=subprocess.STDOUT, start_new_session=True)

    def check_alive(self) -> None:
        code = self.process.poll()
        if code is not None:
            raise UserError(f"the autopilot exited with status {code}: {self.last_line()}")

    def last_line(self) -> str:
        self._log.flush()
        lines = self._log_path.read_text(errors="replace").strip().splitlines()
        return lines[-1] if lines else "(no output)"

    def stop(self) -> int:
        """SIGINT, as a user's Ctrl-C, so it closes its logs; escalate only if it hangs."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            deadline_s = time.monotonic() + STOP_TIMEOUT_S
            while self.process.poll() is None and time.monotonic() < deadline_s:
                time.sleep(0.02)
            if self.process.poll() is None:
                self.process.kill()
        code = self.process.wait()
        self._log.close()
        return code
