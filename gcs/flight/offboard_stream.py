"""The offboard alternative to the mission: the timed trajectory as SET_POSITION_TARGET_LOCAL_NED at 50 Hz.

The stream is paced on the vehicle's simulated time (telemetry's time_boot_ms), so at any
speed-up the vehicle sees 50 setpoints per simulated second, each carrying the trajectory's
position, velocity and acceleration at that instant (PX4 uses all three: feed-forward).
"""

from dataclasses import dataclass

import numpy as np

from gcs.trajectory.types import Trajectory
from sim import vec3
from sim.frames import enu_to_ned
from sim.mavlink import MavComponent, MavFrame, PositionTargetTypemask, mavlink
from sim.vec3 import Vec3

SETPOINT_PERIOD_US = 20_000  # 50 Hz
RESYNC_BEHIND_US = 5 * SETPOINT_PERIOD_US
# Position, velocity and acceleration are used; yaw is held, yaw rate ignored (MAVSDK's 0x0800 plus yaw).
TYPE_MASK_POS_VEL_ACC_YAW = PositionTargetTypemask.YAW_RATE_IGNORE


@dataclass(frozen=True, slots=True)
class TrajectorySample:
    """The trajectory at one instant, in the map's ENU frame (m, m/s, m/s^2)."""

    pos_enu_m: Vec3
    vel_enu_mps: Vec3
    acc_enu_mps2: Vec3


def sample_trajectory(trajectory: Trajectory, at_s: float) -> TrajectorySample:
    """Linear interpolation of the sampled trajectory at `at_s`, held at rest beyond its ends."""
    t_s, pos, vel, acc = trajectory.t_s, trajectory.pos_enu_m, trajectory.vel_enu_mps, trajectory.acc_enu_mps2
    if at_s <= t_s[0]:
        return TrajectorySample(vec3.as_vec3(pos[0]), vec3.ZERO, vec3.ZERO)
    if at_s >= t_s[-1]:
        return TrajectorySample(vec3.as_vec3(pos[-1]), vec3.ZERO, vec3.ZERO)
    i = int(np.searchsorted(t_s, at_s)) - 1
    f = (at_s - t_s[i]) / (t_s[i + 1] - t_s[i])
    def lerp(a: np.ndarray) -> vec3.Vec3:
        return vec3.as_vec3(a[i] + f * (a[i + 1] - a[i]))
    return TrajectorySample(lerp(pos), lerp(vel), lerp(acc))


class OffboardStream:
    """Decides when a setpoint is due and builds it; `start_us` is when the trajectory's t = 0 is flown."""

    def __init__(self, trajectory: Trajectory, yaw_rad: float, target_system: int) -> None:
        self._target_system = target_system
        self._trajectory = trajectory
        self._yaw_rad = yaw_rad
        self.start_us: int | None = None
        self._next_due_us = 0
        self.sent = 0
        self._first_sent_us: int | None = None
        self._last_sent_us: int | None = None
        self.longest_gap_us = 0
        """The longest time between two setpoints sent: what PX4's COM_OF_LOSS_T is measured against."""

    def setpoint_at(self, now_us: int) -> TrajectorySample:
        """Before `start_us` is set, the trajectory's first point (hold at the start)."""
        t0_s = float(self._trajectory.t_s[0])
        at_s = t0_s if self.start_us is None else t0_s + (now_us - self.start_us) * 1e-6
        return sample_trajectory(self._trajectory, at_s)

    def next_due_us(self) -> int:
        return self._next_due_us

    def report(self) -> str:
        """One line: how many setpoints, at what rate, the longest gap (all in the vehicle's time)."""
        span_s = ((self._last_sent_us or 0) - (self._first_sent_us or 0)) * 1e-6
        rate = f" at {(self.sent - 1) / span_s:.1f} Hz" if span_s > 0 else ""
        return (f"offboard stream: {self.sent} setpoints{rate}, the longest gap {self.longest_gap_us / 1000:.0f} ms "
                f"of the vehicle's time")

    def due(self, now_us: int) -> mavlink.MAVLink_set_position_target_local_ned_message | None:
        """The message to send now, or None if the next one is not due yet on simulated time."""
        if now_us < self._next_due_us:
            return None
        # A setpoint a little late keeps the schedule (the next one comes early, the rate stays 50 Hz); one
        # far behind (the vehicle's time jumped) restarts it rather than bursting to catch up.
        behind = now_us - self._next_due_us >= RESYNC_BEHIND_US
        self._next_due_us = (now_us if behind else self._next_due_us) + SETPOINT_PERIOD_US
        self.sent += 1
        if self._last_sent_us is not None:
            self.longest_gap_us = max(self.longest_gap_us, now_us - self._last_sent_us)
        self._first_sent_us = now_us if self._first_sent_us is None else self._first_sent_us
        self._last_sent_us = now_us
        sample = self.setpoint_at(now_us)
        pos, vel, acc = (enu_to_ned(v) for v in (sample.pos_enu_m, sample.vel_enu_mps, sample.acc_enu_mps2))
        return mavlink.MAVLink_set_position_target_local_ned_message(
            now_us // 1000,
            self._target_system,
            MavComponent.AUTOPILOT1,
            MavFrame.LOCAL_NED,
            TYPE_MASK_POS_VEL_ACC_YAW,
            *pos,
            *vel,
            *acc,
            self._yaw_rad,
            0.0,
        )
