"""ParamStore: the running parameter values, in a stable order, with checked changes.

`ParamStore.default()` gathers every table module in `autopilot/params/tables/` (each exports
`PARAMS: tuple[ParamSpec, ...]`) in module-name order, so indices are stable and each owner
keeps its own table. `version` counts accepted changes: a consumer that caches values
compares one integer per step and re-reads only after a change.
"""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil
from collections.abc import Iterable

from autopilot.params import tables
from autopilot.params.spec import ParamError, ParamSpec
from sim.errors import UserError
from sim.quadrotor import VehicleParams


def default_table() -> tuple[ParamSpec, ...]:
    """Every table module's PARAMS, modules in name order."""
    specs: list[ParamSpec] = []
    for module in sorted(pkgutil.iter_modules(tables.__path__), key=lambda m: m.name):
        specs.extend(importlib.import_module(f"{tables.__name__}.{module.name}").PARAMS)
    return tuple(specs)


class ParamStore:
    """Values for a fixed table of ParamSpecs; every change is range-checked, or refused unchanged."""

    def __init__(self, specs: Iterable[ParamSpec]) -> None:
        self._specs = tuple(specs)
        self._index = {spec.name: i for i, spec in enumerate(self._specs)}
        if len(self._index) != len(self._specs):
            names = [spec.name for spec in self._specs]
            raise ValueError(f"parameter names defined twice: {sorted({n for n in names if names.count(n) > 1})}")
        self._values: list[float | int] = [spec.default for spec in self._specs]
        self.version = 0

    @classmethod
    def default(cls, vehicle: VehicleParams | None = None) -> ParamStore:
        """Every table's parameters at their defaults, with the vehicle preset's own defaults over them.

        A preset default that names no parameter or is out of range is a UserError naming the preset.
        """
        specs = list(default_table())
        if vehicle is not None:
            index = {spec.name: i for i, spec in enumerate(specs)}
            for name, value in vehicle.param_defaults:
                if name not in index:
                    raise UserError(f"vehicle {vehicle.name!r}: [param_defaults] names unknown parameter {name!r}")
                spec = specs[index[name]]
                try:
                    specs[index[name]] = dataclasses.replace(spec, default=spec.checked(value))
                except ParamError as exc:
                    raise UserError(f"vehicle {vehicle.name!r}: [param_defaults] {exc}") from None
        return cls(specs)

    @property
    def count(self) -> int:
        return len(self._specs)

    def names(self) -> tuple[str, ...]:
        return tuple(spec.name for spec in self._specs)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def index_of(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise ParamError(f"unknown parameter {name!r}") from None

    def spec(self, name: str) -> ParamSpec:
        return self._specs[self.index_of(name)]

    def spec_at(self, index: int) -> ParamSpec:
        if not 0 <= index < len(self._specs):
            raise ParamError(f"parameter index {index} outside [0, {len(self._specs) - 1}]")
        return self._specs[index]

    def get(self, name: str) -> float | int:
        return self._values[self.index_of(name)]

    def set(self, name: str, value: float | int) -> float | int:
        """Store value (checked against the spec) and return it as stored; ParamError leaves it unchanged."""
        index = self.index_of(name)
        stored = self._specs[index].checked(value)
        if stored != self._values[index]:
            self._values[index] = stored
            self.version += 1
        return stored

    def set_many(self, values: dict[str, float | int]) -> None:
        """Set all of values or, if any is refused, none (ParamError names the first refused)."""
        checked = {name: self.spec(name).checked(value) for name, value in values.items()}
        for name, value in checked.items():
            self.set(name, value)

    def items(self) -> tuple[tuple[str, float | int], ...]:
        return tuple((spec.name, value) for spec, value in zip(self._specs, self._values, strict=True))
