"""GPS receiver: position and velocity with white noise, sampled at rate_hz, delivered delay_s later.

Positions are local NED metres around the origin (the vehicle converts them to latitude and
longitude for GPS_RAW_INT). The reported accuracies eph/epv (1 sigma per axis, m) and the
speed accuracy (m/s) are the noise figures the samples carry, as a receiver reports its own
estimate; with the noise off they are 0. While disabled (an outage) the receiver measures
nothing, and what was in flight still arrives.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from sim.noise import normal_rows
from sim.sensors.spec import GpsSpec
from sim.vec3 import Vec3

if TYPE_CHECKING:
    from sim.quadrotor.simulator import QuadState


FIX_TYPE_NO_FIX = 1
FIX_TYPE_3D = 3
"""Numbered as MAVLink's GPS_FIX_TYPE."""


@dataclass(frozen=True, slots=True)
class GpsSample:
    """time_us is when the position was measured (it arrives delay_s later)."""

    time_us: int
    pos_ned_m: Vec3
    vel_ned_mps: Vec3
    eph_m: float
    epv_m: float
    speed_accuracy_mps: float
    fix_type: int
    satellites: int


class Gps:
    def __init__(self, spec: GpsSpec, rng: np.random.Generator, noise_scale: float = 1.0) -> None:
        self._spec = spec
        self._noise = normal_rows(rng, 6)
        self.noise_scale = noise_scale
        self._delay_us = round(spec.delay_s * 1e6)
        self._in_flight: collections.deque[tuple[int, GpsSample]] = collections.deque()
        self.enabled = True

    @property
    def period_us(self) -> int:
        return round(1e6 / self._spec.rate_hz)

    def reset(self) -> None:
        self._in_flight.clear()
        self.enabled = True

    def measure(self, truth: QuadState) -> None:
        """Take a measurement now (the caller schedules it every period_us)."""
        if not self.enabled:
            return
        k, s = self.noise_scale, self._spec
        p, v = truth.pos_ned_m, truth.vel_ned_mps
        if k != 0.0:
            n = next(self._noise)
            h, z, vh, vz = (k * s.horizontal_noise_m, k * s.vertical_noise_m, k * s.horizontal_vel_noise_mps,
                            k * s.vertical_vel_noise_mps)
            p = (p[0] + h * n[0], p[1] + h * n[1], p[2] + z * n[2])
            v = (v[0] + vh * n[3], v[1] + vh * n[4], v[2] + vz * n[5])
        sample = GpsSample(truth.time_us, p, v, k * s.horizontal_noise_m, k * s.vertical_noise_m,
                           k * s.horizontal_vel_noise_mps, FIX_TYPE_3D, s.satellites)
        self._in_flight.append((truth.time_us + self._delay_us, sample))

    @property
    def next_arrival_us(self) -> float:
        """When the oldest sample in flight arrives (infinity when none is)."""
        return self._in_flight[0][0] if self._in_flight else math.inf

    def arrived(self, now_us: int) -> GpsSample | None:
        """The newest sample that has arrived by now_us (older arrivals in between are dropped), or None."""
        newest = None
        while self._in_flight and self._in_flight[0][0] <= now_us:
            newest = self._in_flight.popleft()[1]
        return newest
