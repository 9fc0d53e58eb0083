"""DESIGN.md's layers: autopilot and gcs never import each other; sim imports neither."""

import ast
import pathlib

import pytest

from tests.conftest import PROJECT_ROOT

pytestmark = pytest.mark.unit

FORBIDDEN = {"sim": {"autopilot", "gcs"}, "autopilot": {"gcs"}, "gcs": {"autopilot"}}


def imported_top_levels(path: pathlib.Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_only_allowed_layers(package: str) -> None:
    violations = [
        f"{path.relative_to(PROJECT_ROOT)} imports {name}"
        for path in sorted((PROJECT_ROOT / package).rglob("*.py"))
        for name in sorted(imported_top_levels(path) & FORBIDDEN[package])
    ]
    assert not violations, violations


def test_the_checker_sees_a_forbidden_import(tmp_path: pathlib.Path) -> None:
    module = tmp_path / "bad.py"
    module.write_text("import os\nfrom gcs.planner import rrt_star\nimport autopilot.control\n")
    assert imported_top_levels(module) >= {"gcs", "autopilot"}
