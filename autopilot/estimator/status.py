"""What the estimator reports: the estimate the controller flies on, and its health for ESTIMATOR_STATUS."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from enum import IntFlag
from typing import NamedTuple

from sim.vec3 import Vec3

Quat = tuple[float, float, float, float]


class EstimatorFlags(IntFlag):
    """ESTIMATOR_STATUS.flags, numbered as MAVLink's ESTIMATOR_STATUS_FLAGS."""

    ATTITUDE = 1
    VELOCITY_HORIZ = 2
    VELOCITY_VERT = 4
    POS_HORIZ_REL = 8
    POS_HORIZ_ABS = 16
    POS_VERT_ABS = 32
    POS_VERT_AGL = 64
    CONST_POS_MODE = 128
    PRED_POS_HORIZ_REL = 256
    PRED_POS_HORIZ_ABS = 512
    GPS_GLITCH = 1024
    ACCEL_ERROR = 2048


class Estimate(NamedTuple):
    """The vehicle's state as the estimator knows it, with QuadState's field names (NED, FRD body, SI).
    A NamedTuple as QuadState: one is built every physics step."""

    time_us: int
    pos_ned_m: Vec3
    vel_ned_mps: Vec3
    acc_ned_mps2: Vec3
    q_wxyz: Quat
    rate_frd_radps: Vec3


new_estimate = functools.partial(tuple.__new__, Estimate)
"""Estimate(*fields) from one tuple of them, without the Python-level __new__ a NamedTuple's constructor runs."""


@dataclass(frozen=True, slots=True)
class EstimatorStatus:
    """Health (ESTIMATOR_STATUS fields) and the innovation checks' counters.

    Test ratios are the last normalised innovation squared over its gate (above 1: rejected).
    Accuracies are one standard deviation from the covariance.
    """

    flags: EstimatorFlags
    vel_test_ratio: float
    pos_horiz_test_ratio: float
    pos_vert_test_ratio: float
    pos_horiz_accuracy_m: float
    pos_vert_accuracy_m: float
    vel_accuracy_mps: float
    dead_reckoning: bool
    gps_pos_fused: int
    gps_pos_rejected: int
    gps_vel_fused: int
    gps_vel_rejected: int
    baro_fused: int
    baro_rejected: int
    gps_position_resets: int
