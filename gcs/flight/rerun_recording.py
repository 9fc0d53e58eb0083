"""The ground station's Rerun recording for a run: its own .rrd, the layout, and on request a live viewer.

A live viewer never makes anything wait: the stream is served (`GrpcServerSink` does not block);
gcs/flight/viewer.py starts the viewer process that connects to it.
"""

import pathlib

import rerun as rr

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
    return rec
