"""The ground station's side of a flight's Rerun recording: telemetry as seen from the ground, and the layout.

Everything is on the `sim_time` timeline (the autopilot's simulated time, from telemetry), in
integer nanoseconds so rows line up with the autopilot's own file. Position reports are buffered
and sent with `send_columns` ten times a (wall-clock) second, never logged one by one.
"""

import time

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from gcs.flight.recorder import FlightRecord
from gcs.flight.summary import distance_to_polyline_m

FLUSH_PERIOD_S = 0.1  # short, so one flush never stalls the offboard stream (1 s of loss is 50 ms at 20x)


def flight_blueprint() -> rrb.Blueprint:
    """3D world on the left; desired versus actual position and velocity, tracking error, rotors on the right."""
    def series(name: str, origin: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(name=name, origin=origin)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="3D", origin="/world"),
            rrb.Vertical(
                rrb.Horizontal(*(series(f"position {axis} (desired, actual)", f"/autopilot/position/{axis}")
                                 for axis in ("north", "east", "down"))),
                rrb.Horizontal(*(series(f"velocity {axis} (desired, actual)", f"/autopilot/velocity/{axis}")
                                 for axis in ("north", "east", "down"))),
                rrb.Horizontal(series("tracking error", "/gcs/tracking_error_m"),
                               series("rotor commands", "/autopilot/rotors")),
                rrb.TextLogView(name="events", origin="/"),
                row_shares=[1, 1, 1, 0.6],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=True,
    )


class FlightLog:
    """Streams the record's new positions to the recording: tracking error, distance to goal, speed."""

    def __init__(self, rec: rr.RecordingStream, record: FlightRecord, trajectory_pos_enu_m: np.ndarray,
                 goal_enu_m: np.ndarray) -> None:
        self._rec = rec
        self._record = record
        self._trajectory = trajectory_pos_enu_m
        self._goal = goal_enu_m
        self._sent_positions = 0
        self._sent_events = 0
        self._last_flush_s = time.monotonic()
        for path, name in (("gcs/tracking_error_m", "distance to the plan"), ("gcs/distance_to_goal_m", "to the goal"),
                           ("gcs/speed_mps", "ground speed")):
            rec.log(path, rr.SeriesLines(names=[name]), static=True)

    def tick(self) -> None:
        if time.monotonic() - self._last_flush_s >= FLUSH_PERIOD_S:
            self.flush()

    def flush(self) -> None:
        self._last_flush_s = time.monotonic()
        new = self._record.positions[self._sent_positions:]
        if new:
            self._sent_positions += len(new)
            times = rr.TimeColumn("sim_time", duration=np.array([p.time_us * 1000 for p in new], dtype="timedelta64[ns]"))
            pos = np.array([p.pos_enu_m for p in new])
            vel = np.array([p.vel_enu_mps for p in new])
            for path, values in (("gcs/tracking_error_m", distance_to_polyline_m(pos, self._trajectory)),
                                 ("gcs/distance_to_goal_m", np.linalg.norm(pos - self._goal, axis=1)),
                                 ("gcs/speed_mps", np.linalg.norm(vel, axis=1))):
                self._rec.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=values))
        for time_us, text in self._record.events[self._sent_events:]:
            self._rec.set_time("sim_time", duration=np.timedelta64(time_us * 1000, "ns"))
            self._rec.log("gcs/events", rr.TextLog(text, level=rr.TextLogLevel.INFO))
        self._sent_events = len(self._record.events)
