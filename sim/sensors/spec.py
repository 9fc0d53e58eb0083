"""Sensor figures of a vehicle preset: one typed record per sensor, read from the preset's [sensors] table.

Every key carries its unit. Densities are continuous white-noise densities (per sqrt(Hz));
a sensor sampled every dt gets a per-sample standard deviation of density / sqrt(dt). Bias
walks are random-walk densities (per sqrt(s)); turn-on biases are the standard deviation of
the bias left after the boot-time calibration, drawn once per reset. Standard deviations are
1 sigma per axis. A preset without [sensors] gets IDEAL_SENSORS (no noise, no delay).
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass, fields

from sim.errors import UserError


@dataclass(frozen=True, slots=True)
class ImuSpec:
    gyro_noise_density_radps_rthz: float
    accel_noise_density_mps2_rthz: float
    gyro_bias_walk_radps_rts: float
    accel_bias_walk_mps2_rts: float
    gyro_bias_turn_on_radps: float
    accel_bias_turn_on_mps2: float


@dataclass(frozen=True, slots=True)
class BaroSpec:
    rate_hz: float
    noise_m: float
    drift_m_rts: float


@dataclass(frozen=True, slots=True)
class HeadingSpec:
    rate_hz: float
    noise_rad: float


@dataclass(frozen=True, slots=True)
class GpsSpec:
    rate_hz: float
    delay_s: float
    horizontal_noise_m: float
    vertical_noise_m: float
    horizontal_vel_noise_mps: float
    vertical_vel_noise_mps: float
    satellites: int


@dataclass(frozen=True, slots=True)
class SensorSpecs:
    imu: ImuSpec
    baro: BaroSpec
    heading: HeadingSpec
    gps: GpsSpec


IDEAL_SENSORS = SensorSpecs(
    ImuSpec(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    BaroSpec(50.0, 0.0, 0.0),
    HeadingSpec(50.0, 0.0),
    GpsSpec(10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 12),
)

_TYPES: dict[str, type] = {"imu": ImuSpec, "baro": BaroSpec, "heading": HeadingSpec, "gps": GpsSpec}
_RATES = ("rate_hz",)
_MAX_RATE_HZ = 500.0
_MAX_GPS_DELAY_S = 0.5


def sensor_specs_from_table(table: object, path: pathlib.Path) -> SensorSpecs:
    """The [sensors] table of a preset file, or UserError naming the file and the key."""
    if not isinstance(table, dict):
        raise UserError(f"{path}: [sensors] must be a table of [sensors.imu], .baro, .heading and .gps")
    records = {}
    for name, cls in _TYPES.items():
        sub = table.get(name)
        if not isinstance(sub, dict):
            raise UserError(f"{path}: missing table [sensors.{name}]")
        records[name] = _record(cls, sub, path, name)
    unknown = sorted(set(table) - set(records))
    if unknown:
        raise UserError(f"{path}: unknown sensor tables {unknown}: expected imu, baro, heading, gps")
    return SensorSpecs(**records)  # type: ignore[arg-type]


def _record(cls: type, sub: dict, path: pathlib.Path, name: str) -> object:
    keys = [f.name for f in fields(cls)]
    unknown, missing = sorted(set(sub) - set(keys)), sorted(set(keys) - set(sub))
    if unknown or missing:
        raise UserError(f"{path}: [sensors.{name}] unknown keys {unknown}, missing keys {missing}")
    values = {}
    for key in keys:
        value = sub[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise UserError(f"{path}: sensors.{name}.{key} = {value!r}: must be a zero or positive number")
        if key in _RATES and not 0.0 < value <= _MAX_RATE_HZ:
            raise UserError(f"{path}: sensors.{name}.{key} = {value!r}: must be in (0, {_MAX_RATE_HZ:g}] Hz")
        if key == "delay_s" and value > _MAX_GPS_DELAY_S:
            raise UserError(f"{path}: sensors.{name}.{key} = {value!r}: at most {_MAX_GPS_DELAY_S} s")
        values[key] = int(value) if key == "satellites" else float(value)
    return cls(**values)
