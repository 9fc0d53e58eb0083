"""The ground station's Rerun recording for a run: its own .rrd, the layout, and on request a live viewer.

A live viewer never makes anything wait: the stream is served (`GrpcServerSink` does not block),
and a viewer process is started that connects to it; if it cannot start, the file is unaffected.
"""

import os
import pathlib
import subprocess
import sys

import rerun as rr
import rerun_cli

from gcs.rerun_flight import flight_blueprint

APPLICATION_ID = "treehop"
VIEWER_PORT = 9876


def open_recording(rrd_path: pathlib.Path, recording_id: str, viewer: bool = False) -> rr.RecordingStream:
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    rec.set_log_time_enabled(False)  # sim_time is the clock that means something; the wall clock differs per process
    sinks: list[rr.FileSink | rr.GrpcServerSink] = [rr.FileSink(str(rrd_path))]
    if viewer:
        server = rr.GrpcServerSink(bind_ip="127.0.0.1", port=VIEWER_PORT, server_memory_limit="512MiB")
        sinks.append(server)
    rec.set_sinks(*sinks, default_blueprint=flight_blueprint())
    if viewer:
        _start_viewer(f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy")
    return rec


def _start_viewer(url: str) -> None:
    binary = os.path.join(os.path.dirname(rerun_cli.__file__), "rerun")
    try:
        subprocess.Popen([binary, url], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    except OSError as error:
        print(f"treehop-gcs: could not start the Rerun viewer ({error}); attach one with: rerun {url}", file=sys.stderr)
        return
    print(f"serving the flight live at {url}; started a viewer (attach another with: rerun {url})")
