"""The ground station's side of a flight's Rerun recording: telemetry as seen from the ground, and the layout.

Everything is on the `sim_time` timeline (the autopilot's simulated time, from telemetry), in
integer nanoseconds so rows line up with the autopilot's own file. Position reports are buffered
and sent with `send_columns` ten times a (wall-clock) second, never logged one by one.

The layout (blueprint) is sent three times, each replacing the one before: a generic one when the
recording opens, one that frames the planned route once there is a plan, and, after the flight, one
whose time selection, plot ranges and trail are the flight from take-off to landed. A viewer opening
the run folder therefore shows the whole flight in every plot and the flown trail in the 3D view.
"""

import time

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.api import VisualizerLike
from rerun.encodings import EntityPathLike

from gcs.flight.recorder import FlightRecord
from gcs.flight.summary import distance_to_polyline_m

FLUSH_PERIOD_S = 0.1  # short, so one flush never stalls the offboard stream (1 s of loss is 50 ms at 20x)
TIMELINE = "sim_time"
_AXES_NED = ("north", "east", "down")
_EYE_DIRECTION = np.array([-0.15, -0.75, 1.0])  # from the route's centre: south of it, a little west, and above (ENU)
_MIN_SPAN_M = 4.0
_EYE_DISTANCE_SPANS = 1.25  # the route's longest extent fits the view's width from this far


def flight_blueprint(route_enu_m: np.ndarray | None = None, flight_ns: tuple[int, int] | None = None) -> rrb.Blueprint:
    """3D world on the left; desired versus actual position and velocity, tracking error, speed, rotors on the right.

    route_enu_m (N, 3): the eye looks at its centre from far enough to see all of it.
    flight_ns: take-off and landed on sim_time; the time selection, the plots' range and the trail's.
    """
    flight = None if flight_ns is None else rr.TimeRange(start=rr.TimeRangeBoundary.absolute(nanos=flight_ns[0]),
                                                         end=rr.TimeRangeBoundary.absolute(nanos=flight_ns[1]))

    def series(name: str, origin: str) -> rrb.TimeSeriesView:
        if flight is None:
            return rrb.TimeSeriesView(name=name, origin=origin)
        return rrb.TimeSeriesView(name=name, origin=origin, axis_x=rrb.TimeAxis(view_range=flight),
                                  time_ranges=rrb.VisibleTimeRange(TIMELINE, range=flight))

    # Hidden at first, one click in the blueprint tree to show: what the planner avoids, and the planned
    # velocity arrows, which would cover the paths and the flown trail.
    overrides: dict[EntityPathLike, VisualizerLike] = {path: rrb.EntityBehavior(visible=False)
                                                       for path in ("world/map/inflated", "world/plan/velocity")}
    if flight is not None:
        overrides["world/vehicle_trail"] = rrb.VisibleTimeRange(TIMELINE, range=flight)
    time_panel = rrb.TimePanel(state="collapsed", timeline=TIMELINE)
    if flight_ns is not None:
        time_panel = rrb.TimePanel(state="collapsed", timeline=TIMELINE, loop_mode="selection",
                                   time_selection=rrb.components.AbsoluteTimeRange(min=flight_ns[0], max=flight_ns[1]))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="3D", origin="/world", overrides=overrides, eye_controls=_eye(route_enu_m)),
            rrb.Vertical(
                rrb.Horizontal(*(series(f"position {axis}, m", f"/autopilot/position/{axis}") for axis in _AXES_NED)),
                rrb.Horizontal(*(series(f"velocity {axis}, m/s", f"/autopilot/velocity/{axis}") for axis in _AXES_NED)),
                rrb.Horizontal(series("tracking error, m", "/gcs/tracking_error_m"),
                               series("ground speed, m/s", "/gcs/speed_mps"),
                               series("rotor commands", "/autopilot/rotors")),
                rrb.TextLogView(name="events", origin="/"),
                row_shares=[1, 1, 1, 0.7],
            ),
            column_shares=[1, 1],
        ),
        time_panel,
        collapse_panels=True,
    )


def _eye(route_enu_m: np.ndarray | None) -> rrb.EyeControls3D | None:
    """An orbit eye on the route's centre, back far enough that the whole route is in view."""
    if route_enu_m is None or not len(route_enu_m):
        return None
    low, high = route_enu_m.min(axis=0), route_enu_m.max(axis=0)
    centre = (low + high) / 2
    span_m = max(float(np.max(high - low)), _MIN_SPAN_M)
    position = centre + _EYE_DIRECTION / np.linalg.norm(_EYE_DIRECTION) * span_m * _EYE_DISTANCE_SPANS
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=position, look_target=centre, eye_up=(0.0, 0.0, 1.0))


class FlightLog:
    """Streams the record's new positions to the recording: tracking error, distance to goal, speed.

    The tracking error is logged only while the vehicle follows the trajectory (from the record's
    follow start to its follow end), as the summary measures it: at rest before take-off and after
    landing the distance to the plan says nothing about tracking.
    """

    def __init__(self, rec: rr.RecordingStream, record: FlightRecord, trajectory_pos_enu_m: np.ndarray,
                 goal_enu_m: np.ndarray) -> None:
        self._rec = rec
        self._record = record
        self._trajectory = trajectory_pos_enu_m
        self._goal = goal_enu_m
        self._sent_positions = 0
        self._sent_events = 0
        self._last_flush_s = time.monotonic()
        for path, name, colour in (("gcs/tracking_error_m", "distance to the plan", (230, 60, 60)),
                                   ("gcs/distance_to_goal_m", "to the goal", (60, 160, 230)),
                                   ("gcs/speed_mps", "ground speed", (80, 200, 120))):
            rec.log(path, rr.SeriesLines(names=[name], colors=[colour]), static=True)
        rec.send_blueprint(flight_blueprint(trajectory_pos_enu_m))

    def tick(self) -> None:
        if time.monotonic() - self._last_flush_s >= FLUSH_PERIOD_S:
            self._send_new()

    def flush(self) -> None:
        """Send what is left; once the vehicle has taken off, the layout of the flight as flown."""
        self._send_new()
        record = self._record
        if record.takeoff_start_us is not None and record.positions:
            end_us = record.landed_us if record.landed_us is not None else record.positions[-1].time_us
            flight_ns = (record.takeoff_start_us * 1000, end_us * 1000)
            self._rec.send_blueprint(flight_blueprint(self._trajectory, flight_ns))

    def _send_new(self) -> None:
        self._last_flush_s = time.monotonic()
        new = self._record.positions[self._sent_positions:]
        if new:
            self._sent_positions += len(new)
            times_us = np.array([p.time_us for p in new], dtype=np.int64)
            pos = np.array([p.pos_enu_m for p in new])
            vel = np.array([p.vel_enu_mps for p in new])
            self._scalars("gcs/distance_to_goal_m", times_us, np.linalg.norm(pos - self._goal, axis=1))
            self._scalars("gcs/speed_mps", times_us, np.linalg.norm(vel, axis=1))
            following = self._following(times_us)
            if following.any():
                self._scalars("gcs/tracking_error_m", times_us[following],
                              distance_to_polyline_m(pos[following], self._trajectory))
        for time_us, text in self._record.events[self._sent_events:]:
            self._rec.set_time(TIMELINE, duration=np.timedelta64(time_us * 1000, "ns"))
            self._rec.log("gcs/events", rr.TextLog(text, level=rr.TextLogLevel.INFO))
        self._sent_events = len(self._record.events)

    def _following(self, times_us: np.ndarray) -> np.ndarray:
        """(N,) bool: the samples taken while the trajectory was followed (to now, if it still is)."""
        start_us, end_us = self._record.follow_start_us, self._record.follow_end_us
        if start_us is None:
            return np.zeros(len(times_us), dtype=bool)
        return (times_us >= start_us) & (times_us <= (end_us if end_us is not None else np.iinfo(np.int64).max))

    def _scalars(self, path: str, times_us: np.ndarray, values: np.ndarray) -> None:
        index = rr.TimeColumn(TIMELINE, duration=(times_us * 1000).astype("timedelta64[ns]"))
        self._rec.send_columns(path, indexes=[index], columns=rr.Scalars.columns(scalars=values))
