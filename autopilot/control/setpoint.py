"""TrajectorySetpoint: what the flight controller is asked to follow, as PX4's trajectory_setpoint.

NED metres, m/s, m/s^2, radians. A NaN component means "not controlled on that axis":
position NaN with a velocity gives velocity control on that axis (takeoff and landing use
this), and acceleration NaN means no feed-forward. An axis with neither a position nor a
velocity is held at zero velocity. yaw_rad NaN holds the heading it had when the yaw
setpoint went away; yawspeed_radps is a feed-forward (NaN = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.vec3 import Vec3

NAN = math.nan
NAN3: Vec3 = (NAN, NAN, NAN)


@dataclass(frozen=True, slots=True)
class TrajectorySetpoint:
    pos_ned_m: Vec3 = NAN3
    vel_ned_mps: Vec3 = NAN3
    acc_ned_mps2: Vec3 = NAN3
    yaw_rad: float = NAN
    yawspeed_radps: float = NAN

    @classmethod
    def hold(cls, pos_ned_m: Vec3, yaw_rad: float = NAN) -> TrajectorySetpoint:
        """Hold a position (velocity and acceleration zero)."""
        return cls(pos_ned_m, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), yaw_rad)
