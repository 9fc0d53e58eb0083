"""The plan files of a run folder: trajectory.csv, path.csv, path_short.csv, mission.plan, mission.waypoints and
plan.json (gcs/mission/plan_file.py is the QGC .plan format alone)."""

import json
import pathlib

import numpy as np

from gcs.mission.plan_file import write_plan
from gcs.mission.wpl_file import write_wpl
from gcs.planning import FlightPlan
from sim.frames import enu_to_ned
from sim.geodesy import LocalProjection

TRAJECTORY_HEADER = "t,x,y,z,vx,vy,vz,ax,ay,az"
PATH_HEADER = "x,y,z"


def write_plan_files(plan: FlightPlan, run_dir: pathlib.Path) -> list[pathlib.Path]:
    """Write the six plan files into `run_dir` (created if missing); returns their paths. ENU, metres, seconds."""
    run_dir = pathlib.Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    trajectory = plan.trajectory
    columns = np.column_stack([trajectory.t_s, trajectory.pos_enu_m, trajectory.vel_enu_mps, trajectory.acc_enu_mps2])
    written = [
        _write_csv(run_dir / "trajectory.csv", TRAJECTORY_HEADER, columns),
        _write_csv(run_dir / "path.csv", PATH_HEADER, plan.raw_path_enu_m),
        _write_csv(run_dir / "path_short.csv", PATH_HEADER, plan.short_path_enu_m),
    ]
    write_plan(run_dir / "mission.plan", plan.mission_items, planned_home_amsl(plan), plan.options.vmax_mps)
    write_wpl(run_dir / "mission.waypoints", plan.mission_items)
    (run_dir / "plan.json").write_text(json.dumps(plan.stats.as_dict(), indent=2) + "\n")
    return written + [run_dir / name for name in ("mission.plan", "mission.waypoints", "plan.json")]


def planned_home_amsl(plan: FlightPlan) -> tuple[float, float, float]:
    """HOME, where the vehicle spawns, as (lat deg, lon deg, alt m AMSL)."""
    return LocalProjection(*plan.options.home).to_global(*enu_to_ned(tuple(plan.home_enu_m.tolist())))


def _write_csv(path: pathlib.Path, header: str, rows: np.ndarray) -> pathlib.Path:
    np.savetxt(path, rows, fmt="%.6f", delimiter=",", header=header, comments="")
    return path
