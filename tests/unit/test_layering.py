"""DESIGN.md's layers: autopilot and gcs never import each other; sim imports neither; only sim's MAVLink
vocabulary imports pymavlink; only the link, main, tlog and Rerun modules touch sockets, files, the wall
clock or rerun."""

import ast
import pathlib

import pytest

from tests.conftest import PROJECT_ROOT

pytestmark = pytest.mark.unit

# sweep is the composition root that holds both sides in one process (in-process flights): nothing imports it.
FORBIDDEN = {"sim": {"autopilot", "gcs", "sweep"}, "autopilot": {"gcs", "sweep"}, "gcs": {"autopilot", "sweep"}}
VOCABULARY = "sim/mavlink"
PYMAVLINK_FREE = ("sim", "autopilot", "gcs")
"""Packages that reach MAVLink only through the vocabulary (its `mavlink` is the dialect's message classes)."""
IO_FREE = ("sim", "autopilot")
"""Packages whose modules, but for the shells below, are pure: no sockets, files, wall clock or rerun."""
IO_SHELLS = {"link.py", "main.py", "hosted.py", "tlog.py", "rerun_log.py", "run_report.py"}
IO_ALLOWED = {
    "sim/clock.py": "the real-time driver paces simulated time by the wall clock (injected, faked in tests)",
    "sim/world/parser.py": "load_map reads the map file the user names",
    "sim/quadrotor/params.py": "load_vehicle reads the preset file the user names",
    "autopilot/params/qgc_params_file.py": "QGC .params load and save",
    "sim/mavlink/signing_key.py": "reads the key file the user names, writes the one keygen makes",
    "autopilot/state_dir.py": "the instance's state folder: parameters, mission, signing state",
}
_IO_MODULES = {"socket", "select", "selectors", "rerun", "time", "datetime"}
_IO_CALLS = {"open", "read_text", "write_text", "read_bytes", "write_bytes"}


def imported_modules(tree: ast.AST) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def imported_top_levels(path: pathlib.Path) -> set[str]:
    return {name.split(".")[0] for name in imported_modules(ast.parse(path.read_text(), filename=str(path)))}


def io_uses(path: pathlib.Path) -> set[str]:
    """The I/O a module reaches for: modules from _IO_MODULES it imports, file calls it makes."""
    tree = ast.parse(path.read_text(), filename=str(path))
    uses = {name for name in imported_modules(tree) if name.split(".")[0] in _IO_MODULES}
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func
            name = func.id if isinstance(func, ast.Name) else func.attr if isinstance(func, ast.Attribute) else None
            if name in _IO_CALLS:
                uses.add(f"{name}()")
    return uses


def _modules(package: str) -> list[pathlib.Path]:
    return sorted((PROJECT_ROOT / package).rglob("*.py"))


def _relative(path: pathlib.Path) -> str:
    return path.relative_to(PROJECT_ROOT).as_posix()


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_only_allowed_layers(package: str) -> None:
    violations = [
        f"{_relative(path)} imports {name}"
        for path in _modules(package)
        for name in sorted(imported_top_levels(path) & FORBIDDEN[package])
    ]
    assert not violations, violations


@pytest.mark.parametrize("package", PYMAVLINK_FREE)
def test_only_the_vocabulary_imports_pymavlink(package: str) -> None:
    violations = [_relative(path) for path in _modules(package)
                  if "pymavlink" in imported_top_levels(path) and not _relative(path).startswith(VOCABULARY + "/")]
    assert not violations, violations


@pytest.mark.parametrize("package", IO_FREE)
def test_only_the_shells_touch_io(package: str) -> None:
    violations = [
        f"{_relative(path)}: {', '.join(sorted(uses))}"
        for path in _modules(package)
        if path.name not in IO_SHELLS and _relative(path) not in IO_ALLOWED and (uses := io_uses(path))
    ]
    assert not violations, violations


def test_the_checker_sees_a_forbidden_import(tmp_path: pathlib.Path) -> None:
    module = tmp_path / "bad.py"
    module.write_text("import os\nfrom gcs.planner import rrt_star\nimport autopilot.control\n")
    assert imported_top_levels(module) >= {"gcs", "autopilot"}


def test_the_checker_sees_io(tmp_path: pathlib.Path) -> None:
    module = tmp_path / "bad.py"
    module.write_text("import time\nfrom socket import socket\nimport rerun as rr\ntext = path.read_text()\n"
                      "with open('x') as f:\n    pass\n")
    assert io_uses(module) == {"time", "socket", "rerun", "read_text()", "open()"}
