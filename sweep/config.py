"""The sweep's config file (TOML) -> its flights: every combination of the listed values.

    [sweep]
    maps = ["../maps/window.txt"]        # map files, relative to the config file
    seeds = [0, 1, 2]                    # or { first = 0, count = 100 }
    modes = ["mission", "offboard"]      # default ["mission"]
    speeds_mps = [1.0, 2.0]              # the plan's cruise speed (--vmax), default [2.0]
    wind = ["0,180", "3,270,0.5"]        # SPEED,DIR[,TURB] as `treehop-gcs fly --wind`, default no wind
    vehicle = "tello"                    # a preset or a preset file

    [planner]
    names = ["best"]                     # --planner, default ["best"]
    margins_m = [0.5]                    # --margin, default [0.5]
    accelerations_mps2 = [1.0]           # --amax, default [1.0]
    iterations = [400]                   # --iterations, default: the planner's adaptive count

Every mistake is a UserError naming the file, the line where it can be found, and the key; nothing runs.
"""

from __future__ import annotations

import itertools
import math
import pathlib
import re
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NoReturn, get_args

from gcs.planner.config import PlannerName
from sim.environment import WindSetting, parse_wind
from sim.errors import UserError
from sim.quadrotor import DEFAULT_PRESET, load_vehicle
from sim.world import DEFAULT_VEHICLE_HALF_EXTENTS_M, World, check_endpoint, load_map, resolve_endpoint
from sweep.job import FlightJob

MODES = ("mission", "offboard")
_KEYS = {
    "sweep": ("maps", "seeds", "modes", "speeds_mps", "wind", "vehicle"),
    "planner": ("names", "margins_m", "accelerations_mps2", "iterations"),
}
_TOML_LINE = re.compile(r"at line (\d+)")


@dataclass(frozen=True, slots=True)
class SweepConfig:
    path: pathlib.Path
    jobs: tuple[FlightJob, ...]
    axes: dict[str, int]  # how many values each key lists, for the plan line

    def describe(self) -> str:
        varied = " x ".join(f"{count} {key}" for key, count in self.axes.items() if count > 1) or "one setting"
        return f"{len(self.jobs)} flights ({varied})"


def load_sweep(path: pathlib.Path) -> SweepConfig:
    """The config's flights in a fixed order (maps, seeds, modes, speeds, wind, planner settings)."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise UserError(f"{path}: {exc.strerror}: give a sweep config file (TOML)") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        found = _TOML_LINE.search(str(exc))
        line = found.group(1) if found else len(text.splitlines()) if "end of document" in str(exc) else None
        where = str(path) if line is None else f"{path}:{line}"
        raise UserError(f"{where}: not valid TOML: {exc}") from None
    return _Reader(path, text, data).config()


class _Reader:
    def __init__(self, path: pathlib.Path, text: str, data: dict) -> None:
        self.path, self.lines, self.data = path, text.splitlines(), data

    def config(self) -> SweepConfig:
        for table, value in self.data.items():
            if table not in _KEYS or not isinstance(value, dict):
                self.fail(table, None, f"unknown table or key {table!r}: the config has [sweep] and [planner]")
            for key in value:
                if key not in _KEYS[table]:
                    self.fail(table, key, f"unknown key: [{table}] takes {', '.join(_KEYS[table])}")
        if "sweep" not in self.data:
            self.fail("sweep", None, "no [sweep] table: it lists at least the maps and the seeds")
        vehicle = self.vehicle()
        maps = self.maps()
        axes: dict[str, list[Any]] = {
            "maps": maps,
            "seeds": self.seeds(),
            "modes": self.values("sweep", "modes", str, ["mission"], self.one_of(MODES)),
            "speeds_mps": self.values("sweep", "speeds_mps", float, [2.0], _positive),
            "wind": self.winds(),
            "names": self.values("planner", "names", str, ["best"], self.one_of(get_args(PlannerName))),
            "margins_m": self.values("planner", "margins_m", float, [0.5], _not_negative),
            "accelerations_mps2": self.values("planner", "accelerations_mps2", float, [1.0], _positive),
            "iterations": self.values("planner", "iterations", int, [None], _at_least_one),
        }
        self.check_endpoints(axes["maps"], axes["margins_m"])
        jobs = tuple(
            FlightJob(index, str(map_path), label, seed, mode, vmax, amax, margin, planner, iterations, wind, vehicle)
            for index, ((map_path, label), seed, mode, vmax, wind, planner, margin, amax, iterations)
            in enumerate(itertools.product(*axes.values()))
        )
        return SweepConfig(self.path, jobs, {key: len(values) for key, values in axes.items()})

    def fail(self, table: str, key: str | None, problem: str, index: int | None = None) -> NoReturn:
        line = self.line_of(table, key) or self.line_of(table, None)  # a missing key: its table
        name = table if key is None else f"{table}.{key}" + ("" if index is None else f"[{index}]")
        raise UserError(f"{self.path}{'' if line is None else f':{line}'}: {name}: {problem}")

    def line_of(self, table: str, key: str | None) -> int | None:
        """The line of `key =` inside [table] (or of the table's header), as the file spells it."""
        current = None
        for number, line in enumerate(self.lines, start=1):
            header = re.match(r"\s*\[([^\]]+)\]", line)
            if header:
                current = header.group(1).strip()
                if key is None and current == table:
                    return number
            elif key is not None and current == table and re.match(rf"\s*{re.escape(key)}\s*=", line):
                return number
        return None

    def raw_list(self, table: str, key: str, default: list) -> list:
        if key not in self.data.get(table, {}):
            return default
        value = self.data[table][key]
        if not isinstance(value, list) or not value:
            self.fail(table, key, f"expected a non-empty list, got {value!r}")
        return value

    def values(self, table: str, key: str, kind: type, default: list, check: Callable[[Any], str | None]) -> list:
        """The list at table.key, each of `kind` (an int is a float too; a bool is neither) and passing `check`."""
        values = self.raw_list(table, key, default)
        if values is default:
            return values
        out = []
        for i, value in enumerate(values):
            ok = isinstance(value, kind) or (kind is float and isinstance(value, int))
            if isinstance(value, bool) or not ok:
                self.fail(table, key, f"expected a {kind.__name__}, got {value!r}", i)
            problem = check(value)
            if problem is not None:
                self.fail(table, key, f"{value!r} {problem}", i)
            out.append(float(value) if kind is float else value)
        return out

    @staticmethod
    def one_of(choices: tuple[str, ...]) -> Callable[[Any], str | None]:
        return lambda value: None if value in choices else f"is not one of {', '.join(choices)}"

    def seeds(self) -> list[int]:
        value = self.data["sweep"].get("seeds")
        if isinstance(value, dict):
            if set(value) != {"first", "count"} or not all(_whole(v) for v in value.values()):
                self.fail("sweep", "seeds", f"expected {{ first = N, count = M }} with whole numbers, got {value!r}")
            if value["first"] < 0 or value["count"] < 1:
                self.fail("sweep", "seeds", f"first must be >= 0 and count >= 1, got {value!r}")
            return list(range(value["first"], value["first"] + value["count"]))
        if value is None:
            self.fail("sweep", "seeds", "missing: list the seeds (seeds = [0, 1]) or give { first = 0, count = 10 }")
        return self.values("sweep", "seeds", int, [], lambda v: None if v >= 0 else "must be >= 0")

    def maps(self) -> list[tuple[pathlib.Path, str]]:
        if "maps" not in self.data["sweep"]:
            self.fail("sweep", "maps", "missing: list the map files (maps = [\"../maps/forest.txt\"])")
        names = self.values("sweep", "maps", str, [], lambda v: None)
        out = []
        for i, name in enumerate(names):
            path = (self.path.parent / name).resolve()
            try:
                world_map = load_map(path)
                for role in ("start", "goal"):
                    resolve_endpoint(world_map, None, role)
            except UserError as exc:
                self.fail("sweep", "maps", f"{name}: {exc}", i)
            out.append((path, name))
        return out

    def check_endpoints(self, maps: list[tuple[pathlib.Path, str]], margins_m: list[float]) -> None:
        """Each map's start and goal clear of its obstacles and walls under each margin (the planner's test)."""
        for path, name in maps:
            world_map = load_map(path)
            for i, margin_m in enumerate(margins_m):
                try:
                    world = World(world_map, margin_m, DEFAULT_VEHICLE_HALF_EXTENTS_M)
                    for role in ("start", "goal"):
                        check_endpoint(world, resolve_endpoint(world_map, None, role), role)
                except UserError as exc:
                    self.fail("planner", "margins_m", f"{margin_m:g} m on {name}: {exc}", i)

    def winds(self) -> list[WindSetting]:
        out = []
        for i, text in enumerate(self.values("sweep", "wind", str, ["0,180"], lambda v: None)):
            try:
                out.append(parse_wind(text))
            except UserError as exc:
                self.fail("sweep", "wind", str(exc).replace("--wind ", "", 1), i)
        return out

    def vehicle(self) -> str:
        name = self.data["sweep"].get("vehicle", DEFAULT_PRESET)
        if not isinstance(name, str):
            self.fail("sweep", "vehicle", f"expected a preset name or file, got {name!r}")
        try:
            load_vehicle(name)
        except UserError as exc:
            self.fail("sweep", "vehicle", str(exc))
        return name


def _whole(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _positive(value: float) -> str | None:
    return None if math.isfinite(value) and value > 0.0 else "must be a positive number"


def _not_negative(value: float) -> str | None:
    return None if math.isfinite(value) and value >= 0.0 else "must be a number >= 0"


def _at_least_one(value: int) -> str | None:
    return None if value >= 1 else "must be at least 1"
