"""The autopilot's Rerun recording (DIR/autopilot.rrd): pose, trail, setpoint and time series on `sim_time`.

High-rate samples go into Python lists (one tuple per sample, about a microsecond) and leave in
columns with `send_columns` every `flush_interval_us` of simulated time; only events, mode
changes and the static vehicle box use `log`. A flush costs milliseconds (some twenty
send_columns calls) whatever it carries, so `flush_interval_for(speedup)` keeps it to one every
FLUSH_PERIOD_WALL_S of wall time: a live viewer sees the same latency at every speed-up, and a
fast run flushes as rarely as a real-time one. Sim time is written as integer nanoseconds so
rows of both processes line up (float seconds truncate in columns but round in set_time).

Entities (3D in the map's ENU frame, z up; series in the autopilot's NED/FRD frames):
  world/vehicle               Transform3D (translation ENU m, rotation body FLU -> ENU)
  world/vehicle/body          Boxes3D, static: the collision box (true size)
  world/vehicle/marker        Points3D, static: a marker much bigger than the box, so the vehicle is easy to find
  world/vehicle/axes          TransformAxes3D, static: the body axes (x forward, y left, z up)
  world/vehicle_trail         LineStrips3D: the flown path so far (10 Hz points)
  world/setpoint              Points3D: the position setpoint (ENU m) when one is controlled (grey, as desired)
  autopilot/position/{north,east,down}     Scalars [desired, actual (true)], m (NED); desired grey, actual orange
  autopilot/velocity/{north,east,down}     Scalars [desired, actual], m/s (NED)
  autopilot/attitude          Scalars [roll, pitch, yaw], deg
  autopilot/rates/{roll,pitch,yaw}         Scalars [desired, actual], deg/s (FRD)
  autopilot/rotors            Scalars [u1, u2, u3, u4], normalised command
  autopilot/armed             Scalars 0/1
  autopilot/estimate/position/{north,east,down}   Scalars [estimate, truth], m (NED): the estimator against the truth
  autopilot/estimate/velocity/{north,east,down}   Scalars [estimate, truth], m/s (NED)
  autopilot/mode              TextLog on each change (PX4 mode name)
  autopilot/signing           Scalars [authenticated, unsigned allowed, then one per Rejection], frames since
                              start, on each change (autopilot/signing_gate.py)
  autopilot/events            TextLog: STATUSTEXT events (arming, modes, failsafes, crashes)
Several vehicles in one process name theirs world/vehicle-I..., world/setpoint-I, autopilot-I/... (instance I).
"""

from pathlib import Path

import numpy as np
import rerun as rr

from autopilot.signing_gate import Rejection, SigningCounters
from autopilot.vehicle import LogSample
from sim.frames import flu_enu_xyzw, ned_to_enu

APPLICATION_ID = "treehop"
TIMELINE = "sim_time"
SAMPLE_INTERVAL_US = 20_000
TRAIL_INTERVAL_US = 100_000
FLUSH_PERIOD_WALL_S = 0.5
MAX_FLUSH_INTERVAL_US = 10_000_000
"""At --speedup max (or above 20x), a flush every 10 s of simulated time."""
_AXES_NED = ("north", "east", "down")
_AXES_FRD = ("roll", "pitch", "yaw")
_LEVELS = {2: rr.TextLogLevel.CRITICAL, 4: rr.TextLogLevel.WARN, 5: rr.TextLogLevel.INFO, 6: rr.TextLogLevel.INFO}
_VEHICLE_RGBA = (230, 120, 30, 255)
_MARKER_RGB = (255, 60, 160)  # apart from the trail's orange and the goal's red
_MARKER_RADIUS_M = 0.35
_TRAIL_RADIUS_M = 0.06
_SETPOINT_RADIUS_M = 0.1
_AXES_LENGTH_M = 0.6
_DESIRED_RGB = (170, 170, 170)
_ACTUAL_RGB = (255, 140, 0)
_ESTIMATE_RGB = (40, 150, 255)


def flush_interval_for(speedup: float) -> int:
    """The simulated time between flushes at this speed-up (inf for max): FLUSH_PERIOD_WALL_S of wall time."""
    return int(min(FLUSH_PERIOD_WALL_S * speedup * 1e6, MAX_FLUSH_INTERVAL_US))


class AutopilotRerunLog:
    """Buffers LogSamples and sends them in columns; writes one .rrd file."""

    def __init__(self, path: Path, recording_id: str, vehicle_half_extents_m: tuple[float, float, float],
                 flush_interval_us: int = flush_interval_for(1.0), entity_suffix: str = "") -> None:
        """`entity_suffix` tells several vehicles' entities apart in one recording ("-171": world/vehicle-171,
        autopilot-171/...); one vehicle's are world/vehicle and autopilot/... ."""
        self._vehicle_path, self._root = f"world/vehicle{entity_suffix}", f"autopilot{entity_suffix}"
        self._setpoint_path = f"world/setpoint{entity_suffix}"
        self._rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        self._rec.set_log_time_enabled(False)  # sim_time is the clock; a wall-clock timeline would be a stray one
        self._rec.save(str(path))
        self._flush_interval_us = flush_interval_us
        self._rows: list[tuple] = []
        self._trail_enu: list[tuple[float, float, float]] = []
        self._next_sample_us = 0
        self._next_trail_us = 0
        self._last_flush_us = 0
        self._last_mode: str | None = None
        self._last_signing: tuple[int, ...] = ()
        self._log_vehicle(vehicle_half_extents_m)
        self._log_series_names()

    def _log_vehicle(self, half_extents_m: tuple[float, float, float]) -> None:
        """The true-size box, and a marker and axes that stay visible when the whole route is in view."""
        rec = self._rec
        path = self._vehicle_path
        rec.log(f"{path}/body", rr.Boxes3D(half_sizes=[half_extents_m], colors=[_VEHICLE_RGBA]), static=True)
        rec.log(f"{path}/marker", rr.Points3D([(0.0, 0.0, 0.0)], radii=_MARKER_RADIUS_M, colors=[_MARKER_RGB]),
                static=True)
        rec.log(f"{self._vehicle_path}/axes", rr.TransformAxes3D(_AXES_LENGTH_M), static=True)
        setpoint_style = rr.Points3D.from_fields(radii=[_SETPOINT_RADIUS_M], colors=[_DESIRED_RGB])
        rec.log(self._setpoint_path, setpoint_style, static=True)

    def _log_series_names(self) -> None:
        desired_actual = rr.SeriesLines(names=["desired", "actual"], colors=[_DESIRED_RGB, _ACTUAL_RGB])
        for group, axes in (("position", _AXES_NED), ("velocity", _AXES_NED), ("rates", _AXES_FRD)):
            for axis in axes:
                self._rec.log(f"{self._root}/{group}/{axis}", desired_actual, static=True)
        estimate_truth = rr.SeriesLines(names=["estimate", "truth"], colors=[_ESTIMATE_RGB, _ACTUAL_RGB])
        for group in ("position", "velocity"):
            for axis in _AXES_NED:
                self._rec.log(f"{self._root}/estimate/{group}/{axis}", estimate_truth, static=True)
        self._rec.log(f"{self._root}/attitude", rr.SeriesLines(names=list(_AXES_FRD)), static=True)
        self._rec.log(f"{self._root}/rotors", rr.SeriesLines(names=["u1", "u2", "u3", "u4"]), static=True)
        self._rec.log(f"{self._root}/armed", rr.SeriesLines(names=["armed"]), static=True)
        signing_names = ["authenticated", "unsigned allowed", *(f"rejected: {r.value}" for r in Rejection)]
        self._rec.log(f"{self._root}/signing", rr.SeriesLines(names=signing_names), static=True)

    def wants_sample(self, now_us: int) -> bool:
        """True when a sample is due (every SAMPLE_INTERVAL_US); the caller then builds and records one."""
        return now_us >= self._next_sample_us

    def record(self, s: LogSample) -> None:
        self._next_sample_us = s.time_us + SAMPLE_INTERVAL_US
        self._rows.append((s.time_us, *s.pos_ned_m, *s.pos_sp_ned_m, *s.vel_ned_mps, *s.vel_sp_ned_mps,
                           *s.q_wxyz, *s.euler_deg, *s.rate_frd_radps, *s.rate_sp_frd_radps,
                           *s.rotor_cmd, float(s.armed), *s.est_pos_ned_m, *s.est_vel_ned_mps))
        if s.time_us >= self._next_trail_us:
            self._next_trail_us = s.time_us + TRAIL_INTERVAL_US
            self._trail_enu.append(ned_to_enu(s.pos_ned_m))
        if s.time_us - self._last_flush_us >= self._flush_interval_us:
            self.flush()

    def event(self, now_us: int, severity: int, text: str) -> None:
        self._set_time(now_us)
        self._rec.log(f"{self._root}/events", rr.TextLog(text, level=_LEVELS.get(severity, rr.TextLogLevel.INFO)))

    def mode(self, now_us: int, name: str) -> None:
        if name != self._last_mode:
            self._last_mode = name
            self._set_time(now_us)
            self._rec.log(f"{self._root}/mode", rr.TextLog(name, level=rr.TextLogLevel.INFO))

    def signing(self, now_us: int, counters: SigningCounters) -> None:
        values = (counters.authenticated, counters.unsigned_allowed, *counters.rejected_by.values())
        if values != self._last_signing:
            self._last_signing = values
            self._set_time(now_us)
            self._rec.log(f"{self._root}/signing", rr.Scalars([float(v) for v in values]))

    def flush(self) -> None:
        """Send the buffered rows in columns."""
        if not self._rows:
            return
        data = np.asarray(self._rows, dtype=np.float64)
        self._rows.clear()
        self._last_flush_us = int(data[-1, 0])
        index = [_time_column(data[:, 0])]
        self._send_pose(index, data)
        self._send_series(index, data)
        if self._trail_enu:
            self._set_time(self._last_flush_us)
            self._rec.log(f"{self._vehicle_path}_trail", rr.LineStrips3D([self._trail_enu], radii=_TRAIL_RADIUS_M,
                                                                 colors=[_VEHICLE_RGBA]))

    def _send_pose(self, index: list, data: np.ndarray) -> None:
        pos_enu = ned_to_enu(data[:, 1:4])
        quat_xyzw = flu_enu_xyzw(data[:, 13:17])
        self._rec.send_columns(self._vehicle_path, indexes=index,
                               columns=rr.Transform3D.columns(translation=pos_enu, quaternion=quat_xyzw))
        setpoint_enu = ned_to_enu(data[:, 4:7])
        controlled = np.all(np.isfinite(setpoint_enu), axis=1)
        if controlled.any():
            rows = np.flatnonzero(controlled)
            sp_index = [_time_column(data[rows, 0])]
            self._rec.send_columns(self._setpoint_path, indexes=sp_index,
                                   columns=rr.Points3D.columns(positions=setpoint_enu[rows]).partition([1] * rows.size))

    def _send_series(self, index: list, data: np.ndarray) -> None:
        for i, axis in enumerate(_AXES_NED):
            self._scalars(f"{self._root}/position/{axis}", index, data[:, [4 + i, 1 + i]])
            self._scalars(f"{self._root}/velocity/{axis}", index, data[:, [10 + i, 7 + i]])
            self._scalars(f"{self._root}/estimate/position/{axis}", index, data[:, [31 + i, 1 + i]])
            self._scalars(f"{self._root}/estimate/velocity/{axis}", index, data[:, [34 + i, 7 + i]])
        for i, axis in enumerate(_AXES_FRD):
            self._scalars(f"{self._root}/rates/{axis}", index, np.degrees(data[:, [23 + i, 20 + i]]))
        self._scalars(f"{self._root}/attitude", index, data[:, 17:20])
        self._scalars(f"{self._root}/rotors", index, data[:, 26:30])
        self._scalars(f"{self._root}/armed", index, data[:, 30:31])

    def _scalars(self, entity: str, index: list, values: np.ndarray) -> None:
        self._rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=values))

    def _set_time(self, now_us: int) -> None:
        self._rec.set_time(TIMELINE, duration=np.timedelta64(now_us * 1000, "ns"))

    def close(self) -> None:
        self.flush()
        self._rec.disconnect()


def _time_column(times_us: np.ndarray) -> rr.TimeColumn:
    return rr.TimeColumn(TIMELINE, duration=(times_us.astype(np.int64) * 1000).astype("timedelta64[ns]"))
