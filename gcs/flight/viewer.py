"""`fly --viewer`: start a Rerun viewer on the recording's live stream, and say whether it really started.

The viewer is a separate process that connects to the stream `open_recording` serves. It may fail
at once (no display, no binary); then the flight goes on, the file is unaffected, and the user is
told why, with the command to attach a viewer later.
"""

import os
import pathlib
import subprocess

import rerun_cli

from gcs.flight.rerun_recording import VIEWER_PORT

VIEWER_URL = f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"


class LiveViewer:
    """The viewer process, its output in `log_path`; `problem()` is why it is not running, or None."""

    def __init__(self, log_path: pathlib.Path) -> None:
        self._log_path = log_path
        self._process: subprocess.Popen | None = None
        self._start_error: str | None = None
        binary = os.path.join(os.path.dirname(rerun_cli.__file__), "rerun")
        try:
            with log_path.open("wb") as log:
                self._process = subprocess.Popen([binary, VIEWER_URL], stdin=subprocess.DEVNULL, stdout=log,
                                                 stderr=subprocess.STDOUT, start_new_session=True)
        except OSError as error:
            self._start_error = f"{error.strerror or error}"

    def problem(self) -> str | None:
        if self._start_error is not None:
            return self._start_error
        assert self._process is not None
        code = self._process.poll()
        if code is None:
            return None
        lines = [line for line in self._log_path.read_text(errors="replace").splitlines() if line.strip()]
        return f"it exited with status {code}: {lines[-1].strip() if lines else '(no output)'}"

    def report(self) -> str:
        """One line for the user: served and watched, or why no viewer is watching."""
        problem = self.problem()
        if problem is None:
            return (f"serving the flight live at {VIEWER_URL}; a viewer is open "
                    f"(attach another with: rerun {VIEWER_URL})")
        return (f"treehop-gcs fly: the Rerun viewer could not start ({problem}); the flight is still served at "
                f"{VIEWER_URL} and recorded to gcs.rrd: attach with: rerun {VIEWER_URL}")
