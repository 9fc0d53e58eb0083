"""Prioritised planning in time (pure): each later vehicle waits at its start until its trajectory keeps clear
of every earlier vehicle's at every instant.

Vehicle k's trajectory is planned alone (RRT*, as for one vehicle); then the smallest start delay, searched in
DELAY_STEP_S steps, is chosen for which its centre stays at least `separation_m` from each earlier vehicle's
centre at every instant, earlier vehicles flying with their own delays. A vehicle waits at its start before
its delay and rests at its goal after its end, and both count. The clock skew between vehicles (their
trajectories start within a step of one simulated clock, not exactly together) is covered by comparing each
instant against the other vehicle's positions TIMING_SLACK_S earlier and later too. Planning around the
earlier vehicles' swept tubes as static obstacles (for a goal that a delay cannot clear) is not built: when no
delay up to `max_delay_s` works, it is a UserError naming the vehicles.
"""

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gcs.trajectory.types import Trajectory
from sim.errors import UserError

DELAY_STEP_S = 0.5
TIMING_SLACK_S = 0.5
CHECK_STEP_S = 0.05
MAX_DELAY_S = 120.0


@dataclass(frozen=True, slots=True)
class TimedTrajectory:
    """A trajectory flown from `delay_s` after the common start; at its start before, at its goal after."""

    trajectory: Trajectory
    delay_s: float

    @property
    def end_s(self) -> float:
        return self.delay_s + self.trajectory.duration_s

    def positions_enu_m(self, t_s: np.ndarray) -> np.ndarray:
        """(N, 3) centres at the common times t_s (N,)."""
        traj = self.trajectory
        local = np.clip(t_s - self.delay_s, 0.0, traj.duration_s)
        return np.column_stack([np.interp(local, traj.t_s, traj.pos_enu_m[:, axis]) for axis in range(3)])


def closest_approach_m(a: TimedTrajectory, b: TimedTrajectory, slack_s: float = TIMING_SLACK_S) -> float:
    """The least distance between the two centres over both flights, b shifted by up to +-slack_s."""
    t_s = np.arange(0.0, max(a.end_s, b.end_s) + slack_s + CHECK_STEP_S, CHECK_STEP_S)
    at_a = a.positions_enu_m(t_s)
    return min(float(np.linalg.norm(at_a - b.positions_enu_m(t_s + shift), axis=1).min())
               for shift in (-slack_s, 0.0, slack_s))


def start_delay_s(trajectory: Trajectory, earlier: Sequence[TimedTrajectory], separation_m: float,
                  max_delay_s: float = MAX_DELAY_S, vehicle: int | None = None) -> float:
    """The smallest delay (a multiple of DELAY_STEP_S) keeping `trajectory` separation_m from every earlier one."""
    for step in range(int(max_delay_s / DELAY_STEP_S) + 1):
        candidate = TimedTrajectory(trajectory, step * DELAY_STEP_S)
        if all(closest_approach_m(candidate, other) >= separation_m for other in earlier):
            return candidate.delay_s
    who = f"vehicle {vehicle if vehicle is not None else len(earlier)}"
    blocking = [i for i, other in enumerate(earlier)
                if closest_approach_m(TimedTrajectory(trajectory, max_delay_s), other) < separation_m]
    raise UserError(f"no start delay up to {max_delay_s:g} s keeps {who} {separation_m:.2f} m from vehicle(s) "
                    f"{', '.join(map(str, blocking))} (a start or goal on another's path?): move its start or goal")


def delayed(trajectory: Trajectory, delay_s: float) -> Trajectory:
    """The same trajectory preceded by delay_s of rest at its start (for a stream that starts with the others)."""
    if delay_s <= 0.0:
        return trajectory
    spacing_s = float(trajectory.t_s[1] - trajectory.t_s[0]) if len(trajectory.t_s) > 1 else CHECK_STEP_S
    wait_t = np.arange(0.0, delay_s, spacing_s)
    rest = np.zeros((len(wait_t), 3))
    return Trajectory(
        t_s=np.concatenate([wait_t, trajectory.t_s + delay_s]),
        pos_enu_m=np.concatenate([np.repeat(trajectory.pos_enu_m[:1], len(wait_t), axis=0), trajectory.pos_enu_m]),
        vel_enu_mps=np.concatenate([rest, trajectory.vel_enu_mps]),
        acc_enu_mps2=np.concatenate([rest, trajectory.acc_enu_mps2]),
    )
