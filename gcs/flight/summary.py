"""The flight's summary (summary.json): did it reach the goal, how closely it followed the plan, how close it came.

- final_distance_m: distance from the goal where the landing began (the end of the trajectory); for
  an interrupted flight, where the vehicle was when the user stopped it.
- reached_goal: no collision, final_distance_m within the course's goal tolerance (0.8 m), and
  landed within that tolerance of the goal horizontally.
- tracking_rms_m / tracking_max_m: distance from each flown position, while the vehicle followed
  the trajectory, to the nearest point of the planned trajectory (the corridor it must keep to).
- min_clearance_m: the flown path's closest approach to a raw obstacle (vehicle centre).
- figures_from: "truth" when the autopilot reported its true path (a spawned autopilot's
  truth.csv, gcs/flight/truth.py): tracking and clearance are then the truth's; "telemetry"
  otherwise: they are measured on the vehicle's own estimate, as reported.
- wind, estimator_error_rms_m / _max_m: the wind as flown and the estimator's position error
  against the truth, from the autopilot's report (null without one).
- achieved_speedup: simulated time from take-off to landed over the wall time it took.
- events: every STATUSTEXT the vehicle sent (time_s on its clock, severity, text): failsafes,
  warnings, mode changes.
- failover: what the vehicle did on its own (gcs/flight/failover.py): the mode it left and the one it
  chose, when, the longest stretch without the link, what it said, whether it was armed and on the
  ground and how far from home; null when it did not fail over.
- interrupted: the user stopped the flight (Ctrl-C). Its figures then cover what was flown: tracking
  up to the interruption, time and length up to the last position heard (the landing that followed);
  a figure of something that never happened (no take-off yet) is null.
"""

import json
import math
import pathlib
from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial import cKDTree

from gcs.flight.recorder import FlightRecord
from gcs.flight.truth import VehicleTruth
from gcs.flight.vehicle_view import VehicleEvent
from sim.mavlink import MavSeverity
from sim.world import World

GOAL_TOLERANCE_M = 0.8


@dataclass(frozen=True, slots=True)
class FlightSummary:
    map: str
    start: list[float]
    goal: list[float]
    seed: int
    mode: str
    speedup: float | str  # "max": as fast as the machine went
    interrupted: bool
    reached_goal: bool
    final_distance_m: float
    collisions: int
    flight_time_s: float
    planned_length_m: float
    flown_length_m: float
    tracking_rms_m: float
    tracking_max_m: float
    min_clearance_m: float
    figures_from: str
    wind: dict[str, float] | None
    estimator_error_rms_m: float
    estimator_error_max_m: float
    wall_time_s: float
    achieved_speedup: float  # simulated flight time over the wall time it took
    events: list[dict[str, object]]
    failover: dict | None = None

    def write(self, path: pathlib.Path) -> None:
        """JSON, with a figure that could not be measured (no flight, no landing) as null."""
        fields = {name: None if isinstance(v, float) and not math.isfinite(v) else v
                  for name, v in asdict(self).items()}
        path.write_text(json.dumps(fields, indent=2, allow_nan=False) + "\n")

    def table(self) -> str:
        rows = [(name, _format(value)) for name, value in asdict(self).items()]
        width = max(len(name) for name, _ in rows)
        return "\n".join(f"{name:<{width}}  {value}" for name, value in rows)


def _severity_name(severity: int) -> str:
    """MAV_SEVERITY's name, or the number a vehicle sent outside it."""
    return MavSeverity(severity).name if severity in MavSeverity._value2member_map_ else str(severity)


def _format(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.3f}" if math.isfinite(value) else "-"  # not measured: it did not happen
    if isinstance(value, list) and all(isinstance(v, dict) for v in value):
        return f"{len(value)} (in summary.json)"
    if isinstance(value, list):
        return "(" + ", ".join(f"{v:.3f}" for v in value) + ")"
    if isinstance(value, dict):
        return ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}" for k, v in value.items())
    return str(value)


def polyline_length_m(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()) if len(points) > 1 else 0.0


def distance_to_polyline_m(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """For each point (N,3), the exact distance to the nearest point of the polyline (K,3).

    It runs while the vehicle flies (the Rerun flush, every tenth of a second), so it must not cost
    N x K: a k-d tree of the vertices gives each point's nearest vertex (distance d), and only the
    segments with an end within d + half the longest segment can hold a nearer point (that point
    lies within half a segment of one of its ends), so only those are measured.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    polyline = np.asarray(polyline, dtype=float).reshape(-1, 3)
    if len(polyline) == 1 or not len(points):
        return np.linalg.norm(points - polyline[0], axis=1)
    tree = cKDTree(polyline)
    vertex_m, _ = tree.query(points)
    half_segment_m = 0.5 * float(np.linalg.norm(np.diff(polyline, axis=0), axis=1).max())
    near = tree.query_ball_point(points, vertex_m + half_segment_m + 1e-9)
    counts = np.fromiter((len(v) for v in near), dtype=np.int64, count=len(points))
    owner = np.repeat(np.arange(len(points)), counts)
    vertex = np.concatenate([np.asarray(v, dtype=np.int64) for v in near])
    # The segments on both sides of each candidate vertex.
    owner = np.concatenate([owner, owner])
    segment = np.clip(np.concatenate([vertex - 1, vertex]), 0, len(polyline) - 2)
    a, b = polyline[segment], polyline[segment + 1]
    ab = b - a
    p = points[owner]
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18), 0.0, 1.0)
    distance = np.linalg.norm(p - (a + t[:, None] * ab), axis=1)
    out = vertex_m.copy()
    np.minimum.at(out, owner, distance)
    return out


@dataclass(frozen=True, slots=True)
class FlightFacts:
    """What the summary is computed from, besides the record."""

    map_path: str
    start_enu_m: np.ndarray
    goal_enu_m: np.ndarray
    seed: int
    mode: str
    speedup: float
    trajectory_pos_enu_m: np.ndarray
    collisions: int
    wall_time_s: float
    interrupted: bool = False
    end_wall_s: float | None = None  # monotonic wall clock when the flight ended, if it never landed
    events: tuple[VehicleEvent, ...] = ()
    failover: dict | None = None


def summarize(record: FlightRecord, facts: FlightFacts, world: World,
              truth: VehicleTruth | None = None) -> FlightSummary:
    times_us = np.array([p.time_us for p in record.positions], dtype=np.int64)
    flown = np.array([p.pos_enu_m for p in record.positions], dtype=float).reshape(-1, 3)
    last_us = int(times_us[-1]) if len(times_us) else None
    # An interrupted flight ends where it was last heard of: each phase that began is measured up to there.
    cut_us = record.interrupted_us if record.interrupted_us is not None else last_us
    follow_end_us = record.follow_end_us if record.follow_end_us is not None else cut_us
    end_us = record.landed_us if record.landed_us is not None else last_us
    measured_times_us, measured = (truth.times_us, truth.pos_enu_m) if truth is not None else (times_us, flown)
    if record.follow_start_us is not None and follow_end_us is not None:
        following = measured[(measured_times_us >= record.follow_start_us) & (measured_times_us <= follow_end_us)]
    else:
        following = measured[:0]
    tracking = distance_to_polyline_m(following, facts.trajectory_pos_enu_m) if len(following) else np.array([np.nan])
    landing_us = record.landing_start_us if record.landing_start_us is not None else cut_us
    final_distance_m = _distance_at(landing_us, times_us, flown, facts.goal_enu_m)
    landed_offset_m = float(np.hypot(*(flown[-1, :2] - facts.goal_enu_m[:2]))) if len(flown) else np.inf
    took_off = record.takeoff_start_us is not None and end_us is not None
    flight_us = end_us - record.takeoff_start_us if took_off else None  # type: ignore[operator]
    return FlightSummary(
        map=facts.map_path,
        start=[float(v) for v in facts.start_enu_m],
        goal=[float(v) for v in facts.goal_enu_m],
        seed=facts.seed,
        mode=facts.mode,
        speedup="max" if facts.speedup == math.inf else facts.speedup,
        interrupted=facts.interrupted,
        reached_goal=bool(facts.collisions == 0 and record.landed_us is not None
                          and final_distance_m <= GOAL_TOLERANCE_M and landed_offset_m <= GOAL_TOLERANCE_M),
        final_distance_m=final_distance_m,
        collisions=facts.collisions,
        flight_time_s=max(0.0, flight_us * 1e-6) if flight_us is not None else math.nan,
        planned_length_m=polyline_length_m(facts.trajectory_pos_enu_m),
        flown_length_m=polyline_length_m(measured) if took_off else math.nan,
        tracking_rms_m=float(np.sqrt(np.mean(tracking ** 2))),
        tracking_max_m=float(tracking.max()),
        min_clearance_m=float(world.clearance_m(measured).min()) if len(measured) else float("nan"),
        figures_from="truth" if truth is not None else "telemetry",
        wind=truth.wind if truth is not None else None,
        estimator_error_rms_m=truth.estimator_error_rms_m if truth is not None else float("nan"),
        estimator_error_max_m=truth.estimator_error_max_m if truth is not None else float("nan"),
        wall_time_s=facts.wall_time_s,
        achieved_speedup=_achieved_speedup(record, flight_us, facts.end_wall_s),
        events=[{"time_s": e.time_us * 1e-6, "severity": _severity_name(e.severity), "text": e.text}
                for e in facts.events],
        failover=facts.failover,
    )


def _achieved_speedup(record: FlightRecord, flight_us: int | None, end_wall_s: float | None) -> float:
    end_s = record.landed_wall_s if record.landed_wall_s is not None else end_wall_s
    if flight_us is None or record.takeoff_wall_s is None or end_s is None or end_s <= record.takeoff_wall_s:
        return math.nan
    return flight_us * 1e-6 / (end_s - record.takeoff_wall_s)


def _distance_at(time_us: int | None, times_us: np.ndarray, flown: np.ndarray, goal_enu_m: np.ndarray) -> float:
    if time_us is None or not len(times_us):
        return float("inf")
    i = min(int(np.searchsorted(times_us, time_us)), len(times_us) - 1)
    return float(np.linalg.norm(flown[i] - goal_enu_m))
