"""QGroundControl `.params` files: tab-separated vehicle id, component id, name, value, MAV_PARAM_TYPE.

Reading accepts any whitespace and skips `#` lines, as QGC does; writing uses tabs. Loading
checks the whole file before changing anything: a malformed line or a refused value is a
UserError naming file:line. Names the store does not know and lines whose type differs from
the parameter's are skipped and reported, as QGC skips them.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

from autopilot.params.spec import ParamError, ParamType
from autopilot.params.store import ParamStore
from sim.errors import UserError


@dataclass(frozen=True, slots=True)
class ParamsFileLoad:
    """What a load did: the names applied, and the names skipped as unknown or of another type."""

    applied: tuple[str, ...]
    unknown: tuple[str, ...]
    type_mismatch: tuple[str, ...]


def format_params(store: ParamStore, vehicle_id: int = 1, component_id: int = 1) -> str:
    """The store as .params text, in table order."""
    lines = [f"# Onboard parameters for Vehicle {vehicle_id}", "#", "# Stack: PX4 Pro", "# Vehicle: Multi-Rotor",
             "#", "# Vehicle-Id Component-Id Name Value Type"]
    for name, value in store.items():
        param_type = store.spec(name).type
        text = str(int(value)) if param_type is ParamType.INT32 else repr(float(value))
        lines.append(f"{vehicle_id}\t{component_id}\t{name}\t{text}\t{int(param_type)}")
    return "\n".join(lines) + "\n"


def apply_params_text(store: ParamStore, text: str, source: str = "<params>") -> ParamsFileLoad:
    """Check every line of .params text, then apply them all; UserError (source:line) changes nothing."""
    updates: dict[str, float | int] = {}
    unknown: list[str] = []
    mismatch: list[str] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        fields = raw.split()
        if not fields or fields[0].startswith("#"):
            continue
        if len(fields) != 5:
            raise UserError(
                f"{source}:{number}: expected 'vehicle-id component-id name value type', got {raw.strip()!r}"
            )
        name, value_text, type_text = fields[2], fields[3], fields[4]
        if name not in store:
            unknown.append(name)
            continue
        spec = store.spec(name)
        if type_text != str(int(spec.type)):
            mismatch.append(name)
            continue
        try:
            updates[name] = spec.checked(float(value_text))
        except (ValueError, ParamError) as exc:
            raise UserError(f"{source}:{number}: {exc}: fix the value or delete the line") from None
    store.set_many(updates)
    return ParamsFileLoad(tuple(updates), tuple(unknown), tuple(mismatch))


def load_params_file(store: ParamStore, path: str | pathlib.Path) -> ParamsFileLoad:
    """Apply a .params file to the store (see apply_params_text)."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot read the parameter file: {exc}") from None
    return apply_params_text(store, text, str(path))


def save_params_file(store: ParamStore, path: str | pathlib.Path, vehicle_id: int = 1, component_id: int = 1) -> None:
    pathlib.Path(path).write_text(format_params(store, vehicle_id, component_id))
