"""Sensor faults: what a failing sensor delivers in place of its sample (pure).

PX4's simulator acts on a failure injection at the sensor's output: a sensor that is OFF
publishes nothing, a STUCK one repeats its last good sample (with each new sample's time, as
a driver stamps what it publishes), and a WRONG GPS reports a position and velocity offset by a
fixed amount (PX4's failureInjection: one degree of latitude and longitude, 100 m of altitude
and a velocity of a few m/s). `FaultFilter.pass_on(sample)` applies the fault to one sample.
"""

from __future__ import annotations

import dataclasses
import enum
from typing import Generic, Protocol, TypeVar


class Fault(enum.Enum):
    OK = "ok"
    OFF = "off"
    STUCK = "stuck"
    WRONG = "wrong"


class _Timed(Protocol):
    @property
    def time_us(self) -> int: ...


Sample = TypeVar("Sample", bound=_Timed)


class FaultFilter(Generic[Sample]):
    """One sensor's fault; `pass_on(sample)` returns what the failing sensor delivers (None: nothing)."""

    def __init__(self) -> None:
        self.fault = Fault.OK
        self._last: Sample | None = None

    def reset(self) -> None:
        self.fault = Fault.OK
        self._last = None

    def pass_on(self, sample: Sample | None) -> Sample | None:
        if sample is None or self.fault is Fault.OFF:
            return None
        if self.fault is Fault.STUCK:
            last = self._last
            return None if last is None else _restamped(last, sample.time_us)
        self._last = sample
        return sample


def _restamped(sample: Sample, time_us: int) -> Sample:
    """The sample with another time: the IMU, baro and heading samples are NamedTuples, the GPS's a dataclass."""
    if isinstance(sample, tuple):
        return sample._replace(time_us=time_us)  # type: ignore[attr-defined]
    return dataclasses.replace(sample, time_us=time_us)  # type: ignore[type-var]
