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

from gcs.flight.flight_link import FlightError
from sim.clock import format_speedup
from sim.environment import WindSetting
from sim.errors import AUTOPILOT_READY_PREFIX, UserError

STOP_TIMEOUT_S = 10.0
READY_TIMEOUT_S = 30.0  # wall time to import, load the map and open the ports; a second or two normally
READY_POLL_S = 0.05


@dataclass(frozen=True, slots=True)
class AutopilotLaunch:
    """How to start the autopilot so that it matches the flight."""

    map_path: pathlib.Path
    start_enu_m: tuple[float, float, float]
    instance: int
    speedup: float
    run_dir: pathlib.Path
    recording_id: str
    wind: WindSetting | None = None
    signing_key: pathlib.Path | None = None
    failures: tuple[str, ...] = ()
    """`--fail` values passed on as they are (the autopilot checks them and a bad one is its error line)."""
    more_starts_enu_m: tuple[tuple[float, float, float], ...] = ()
    """Several vehicles (--vehicles): the starts of instances instance+1, instance+2, ..."""

    def argv(self) -> list[str]:
        starts = [arg for x, y, z in (self.start_enu_m, *self.more_starts_enu_m)
                  for arg in ("--start", f"{x!r},{y!r},{z!r}")]
        wind = [] if self.wind is None else ["--wind", self.wind.option()]
        vehicles = ["--vehicles", str(1 + len(self.more_starts_enu_m))] if self.more_starts_enu_m else []
        return [sys.executable, "-m", "autopilot", "--map", str(self.map_path), *starts, *vehicles,
                "--instance", str(self.instance), "--speedup", _speedup_arg(self.speedup),
                "--run-dir", str(self.run_dir), "--rerun-recording-id", self.recording_id, *wind,
                *(["--signing-key", str(self.signing_key)] if self.signing_key is not None else []),
                *(arg for failure in self.failures for arg in ("--fail", failure))]


def _speedup_arg(speedup: float) -> str:
    text = format_speedup(speedup)
    return text if text == "max" else repr(speedup)


class SpawnedAutopilot:
    """The child autopilot process. `wait_ready()` and `check_alive()` turn an exit into its own error line."""

    def __init__(self, launch: AutopilotLaunch) -> None:
        self._log_path = launch.run_dir / "autopilot.log"
        self._log = self._log_path.open("wb")
        # Its own session, so a Ctrl-C at the terminal reaches only the ground station, which lands
        # the vehicle first and then stops the autopilot itself.
        self.process = subprocess.Popen(launch.argv(), stdin=subprocess.DEVNULL, stdout=self._log,
                                        stderr=subprocess.STDOUT, start_new_session=True)

    def wait_ready(self) -> str:
        """Block until the autopilot printed its ready line (its ports are its own); returns that line.

        Until then a heartbeat on its ports may be another process's vehicle (on a port clash the
        spawned one exits, and the one already there keeps talking)."""
        deadline_s = time.monotonic() + READY_TIMEOUT_S
        while True:
            ready = [line for line in self._lines() if line.startswith(AUTOPILOT_READY_PREFIX)]
            if ready:
                return ready[0]
            self.check_alive()
            if time.monotonic() > deadline_s:
                raise UserError(f"the spawned autopilot did not report ready within {READY_TIMEOUT_S:.0f} s "
                                f"(see {self._log_path})")
            time.sleep(READY_POLL_S)

    def check_alive(self) -> None:
        code = self.process.poll()
        if code is not None:
            raise UserError(f"the spawned autopilot exited with status {code} before the flight: {self.last_line()}")

    def check_running(self) -> None:
        """A FlightLink ticker: the flight ends at once if our autopilot does (its vehicle is gone)."""
        code = self.process.poll()
        if code is not None:
            raise FlightError(f"the spawned autopilot exited with status {code}: {self.last_line()}")

    def last_line(self) -> str:
        lines = self._lines()
        return lines[-1] if lines else "(no output)"

    def _lines(self) -> list[str]:
        self._log.flush()
        return [line.strip() for line in self._log_path.read_text(errors="replace").splitlines() if line.strip()]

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
