"""Sampling the timed trajectory: profile time -> arc length -> spline parameter, derivatives by the chain rule.

With u-dot = s-dot / |r'| and u-ddot = (s-ddot - (r'.r'') / |r'| u-dot^2) / |r'|, the velocity is r' u-dot
and the acceleration r'' u-dot^2 + r' u-ddot. A final uniform time scaling (time stretched by a factor,
speed divided by it and acceleration by its square) makes every sample respect the limits.
"""

import math

import numpy as np

from gcs.trajectory.bspline import PathSpline
from gcs.trajectory.timing import (
    TANGENTIAL_SHARE,
    GridProfile,
    SpeedProfile,
    TrapezoidProfile,
    arc_grid_m,
    curve_speed_limit,
    time_scale,
)
from gcs.trajectory.types import Trajectory

MAX_SAMPLE_SPACING_S = 0.02
_SCALING_ROUNDS = 8
_SCALING_SLACK = 1.0 + 1e-6


def time_trajectory(
    spline: PathSpline,
    vmax_mps: float,
    amax_mps2: float,
    curvature_limited: bool = False,
    spacing_s: float = MAX_SAMPLE_SPACING_S,
) -> Trajectory:
    """Rest-to-rest trajectory along `spline` under |v| <= vmax_mps and |a| <= amax_mps2 at every sample.

    The speed profile is the trapezoid along arc length, or with `curvature_limited` the fastest profile
    that also slows for curves; either way a uniform time scaling then removes any excess.
    """
    profile = (
        curvature_profile(spline, vmax_mps, amax_mps2)
        if curvature_limited
        else TrapezoidProfile.fastest(spline.length_m, vmax_mps, amax_mps2)
    )
    stretch = 1.0
    for _ in range(_SCALING_ROUNDS):
        trajectory = sample(spline, profile, stretch, spacing_s)
        factor = time_scale(trajectory.max_speed_mps, trajectory.max_acceleration_mps2, vmax_mps, amax_mps2)
        if factor <= 1.0:
            return trajectory
        stretch *= factor * _SCALING_SLACK
    raise RuntimeError(f"time scaling did not converge after {_SCALING_ROUNDS} rounds (stretch {stretch:.4g})")


def curvature_profile(spline: PathSpline, vmax_mps: float, amax_mps2: float) -> GridProfile:
    """The fastest profile whose lateral acceleration in the spline's curves stays within a share of amax."""
    s_m = arc_grid_m(spline.length_m)
    _, d1, d2 = spline.evaluate(spline.u_at_arc_length(s_m))
    curvature_1pm = np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3
    return GridProfile.under_limits(
        s_m, curve_speed_limit(curvature_1pm, vmax_mps, amax_mps2), TANGENTIAL_SHARE * amax_mps2
    )


def sample(spline: PathSpline, profile: SpeedProfile, stretch: float, spacing_s: float) -> Trajectory:
    """Samples at most `spacing_s` apart of `profile` along `spline`, its time stretched by `stretch` >= 1."""
    duration_s = profile.duration_s * stretch
    count = max(2, math.ceil(duration_s / spacing_s) + 1)
    t_s = np.linspace(0.0, duration_s, count)
    s_m, s_dot, s_ddot = profile.evaluate(t_s / stretch)
    u_m = spline.u_at_arc_length(s_m)
    pos, d1, d2 = spline.evaluate(u_m)
    d1_norm = np.linalg.norm(d1, axis=1)
    u_dot = s_dot / d1_norm
    u_ddot = (s_ddot - np.einsum("ij,ij->i", d1, d2) / d1_norm * u_dot**2) / d1_norm
    vel = d1 * u_dot[:, None] / stretch
    acc = (d2 * (u_dot**2)[:, None] + d1 * u_ddot[:, None]) / stretch**2
    return Trajectory(t_s=t_s, pos_enu_m=pos, vel_enu_mps=vel, acc_enu_mps2=acc)
