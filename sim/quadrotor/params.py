"""Vehicle parameters: one typed record per quadrotor, loaded from a preset file with units.

Presets live in `sim/quadrotor/presets/<name>.toml`; every key carries its unit
(`mass_kg`, `rotor_thrust_max_n`, ...). `load_vehicle("tello")` loads a shipped preset,
`load_vehicle(path)` any file of the same form. A missing, unknown or out-of-range key is a
`UserError` naming the file and the key. An optional `[param_defaults]` table gives the
airframe's own autopilot parameter defaults, as a PX4 airframe file does: the controller's
gains are in normalised units, so a vehicle with another torque-to-inertia ratio needs its
own rate gains (`ParamStore.default(vehicle)` applies them). An optional `[sensors]` table gives
the noise figures of its IMU, barometer, heading source and GPS, with their sources
(sim/sensors/spec.py); without one the sensors are ideal. An optional `[battery]` table gives its
flight pack (sim/quadrotor/battery.py: cells, capacity, internal resistance, the open-circuit
voltage curve and the currents drawn); without one a generic 3S 5 Ah pack.
"""

from __future__ import annotations

import math
import pathlib
import tomllib
from dataclasses import dataclass

from sim.errors import UserError
from sim.quadrotor.battery import GENERIC_BATTERY, BatterySpec, battery_spec_from_table
from sim.sensors.spec import IDEAL_SENSORS, SensorSpecs, sensor_specs_from_table
from sim.vec3 import Vec3

PRESETS_DIR = pathlib.Path(__file__).resolve().parent / "presets"
DEFAULT_PRESET = "tello"

Vec2 = tuple[float, float]


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """A quadrotor's physical constants, SI units, body frame FRD.

    Rotor thrust and reaction torque are linear in the normalised command u in [0, 1]:
    thrust_i = u_i * rotor_thrust_max_n along body -z, yaw torque_i = yaw_sign_i * u_i *
    rotor_torque_max_nm about body z. The collision box is axis-aligned in the world and
    centred on the vehicle's position.
    """

    name: str
    mass_kg: float
    inertia_xx_kgm2: float
    inertia_yy_kgm2: float
    inertia_zz_kgm2: float
    rotor_pos_frd_m: tuple[Vec2, Vec2, Vec2, Vec2]
    rotor_thrust_max_n: float
    rotor_torque_max_nm: float
    rotor_yaw_sign: tuple[int, int, int, int]
    motor_time_constant_s: float
    drag_linear_nspm: float
    gravity_mps2: float
    box_half_extents_m: Vec3
    param_defaults: tuple[tuple[str, float], ...] = ()
    """Autopilot parameter defaults for this airframe (PX4 airframe-file style), e.g. its rate gains."""
    sensors: SensorSpecs = IDEAL_SENSORS
    """Noise figures of the vehicle's sensors (the preset's [sensors] table)."""
    battery: BatterySpec = GENERIC_BATTERY
    """The flight pack (the preset's [battery] table)."""

    @property
    def weight_n(self) -> float:
        return self.mass_kg * self.gravity_mps2

    @property
    def hover_cmd(self) -> float:
        """The rotor command (all four equal) whose thrust balances the weight."""
        return self.weight_n / (4.0 * self.rotor_thrust_max_n)


_POSITIVE = ("mass_kg", "inertia_xx_kgm2", "inertia_yy_kgm2", "inertia_zz_kgm2",
             "rotor_thrust_max_n", "rotor_torque_max_nm", "gravity_mps2")
_NON_NEGATIVE = ("motor_time_constant_s", "drag_linear_nspm")


def load_vehicle(name_or_path: str | pathlib.Path = DEFAULT_PRESET) -> VehicleParams:
    """A shipped preset by name ("tello", "x500") or a preset file by path."""
    path = _preset_path(name_or_path)
    try:
        table = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise UserError(f"{path}: cannot read vehicle preset: {exc}") from None
    return _from_table(table, path)


def preset_names() -> tuple[str, ...]:
    return tuple(sorted(p.stem for p in PRESETS_DIR.glob("*.toml")))


def _preset_path(name_or_path: str | pathlib.Path) -> pathlib.Path:
    text = str(name_or_path)
    if text in preset_names():
        return PRESETS_DIR / f"{text}.toml"
    path = pathlib.Path(text)
    if path.suffix == ".toml" and path.is_file():
        return path
    raise UserError(f"unknown vehicle {text!r}: use one of {', '.join(preset_names())} or a path to a .toml preset")


def _from_table(table: dict, path: pathlib.Path) -> VehicleParams:
    fields = set(VehicleParams.__dataclass_fields__)
    unknown = sorted(set(table) - fields)
    missing = sorted(fields - set(table) - {"param_defaults", "sensors", "battery"})
    if unknown or missing:
        raise UserError(f"{path}: unknown keys {unknown}, missing keys {missing}: see the shipped presets")
    for key in _POSITIVE + _NON_NEGATIVE:
        value = table[key]
        if isinstance(value, bool):
            raise UserError(f"{path}: {key} = {value!r}: must be a number")
        bad = not isinstance(value, (int, float)) or not math.isfinite(value)
        if bad or value < 0.0 or (key in _POSITIVE and value == 0.0):
            sign = "positive" if key in _POSITIVE else "zero or positive"
            raise UserError(f"{path}: {key} = {value!r}: must be a {sign} number")
    try:
        rotors = tuple((float(x), float(y)) for x, y in table["rotor_pos_frd_m"])
        signs = tuple(int(s) for s in table["rotor_yaw_sign"])
        box = tuple(float(h) for h in table["box_half_extents_m"])
    except (TypeError, ValueError):
        raise UserError(f"{path}: rotor_pos_frd_m, rotor_yaw_sign or box_half_extents_m is malformed") from None
    if len(rotors) != 4 or len(signs) != 4 or any(s not in (-1, 1) for s in signs):
        raise UserError(f"{path}: expected four rotors [x, y] and four yaw signs of +1 or -1")
    if len(box) != 3 or not all(h > 0.0 for h in box):
        raise UserError(f"{path}: box_half_extents_m must be three positive half extents in metres")
    param_defaults = table.get("param_defaults", {})
    if not isinstance(param_defaults, dict) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in param_defaults.values()):
        raise UserError(f"{path}: [param_defaults] must map parameter names to numbers")
    sensors = sensor_specs_from_table(table["sensors"], path) if "sensors" in table else IDEAL_SENSORS
    return VehicleParams(
        **{key: float(table[key]) for key in _POSITIVE + _NON_NEGATIVE},
        name=str(table["name"]),
        rotor_pos_frd_m=rotors,  # type: ignore[arg-type]
        rotor_yaw_sign=signs,  # type: ignore[arg-type]
        box_half_extents_m=box,  # type: ignore[arg-type]
        param_defaults=tuple(sorted(param_defaults.items())),
        sensors=sensors,
        battery=battery_spec_from_table(table["battery"], path) if "battery" in table else GENERIC_BATTERY,
    )
