"""`fly --viewer` on a machine without a display: the viewer's failure is reported, not claimed as a success."""

import time

import pytest

from gcs.flight.viewer import VIEWER_URL, LiveViewer

pytestmark = pytest.mark.sitl

EXIT_WAIT_S = 30.0


def test_a_viewer_that_cannot_open_a_window_is_reported_with_its_reason(tmp_path, monkeypatch) -> None:
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(name, raising=False)
    viewer = LiveViewer(tmp_path / "viewer.log")
    deadline_s = time.monotonic() + EXIT_WAIT_S
    while viewer.problem() is None and time.monotonic() < deadline_s:
        time.sleep(0.05)  # waiting for a real process to exit, not standing in for simulated time
    problem = viewer.problem()
    assert problem is not None and problem.startswith("it exited with status ")
    assert "DISPLAY" in problem  # the viewer's own reason, from viewer.log
    report = viewer.report()
    assert report.startswith("treehop-gcs fly: the Rerun viewer could not start (") and f"rerun {VIEWER_URL}" in report
    assert "a viewer is open" not in report
