"""Shared fixtures. MAVLINK20 is set here, before any test module imports pymavlink."""

import os

os.environ["MAVLINK20"] = "1"

import pathlib

import numpy as np
import pytest
from hypothesis import settings

pytest_plugins = ["tests.udp_ports"]  # which tests may run side by side: by the UDP ports they declare

# CI replays the same examples on every run and keeps no example database: a failure there is
# reproducible from the log alone, and no earlier run's failure is replayed in a later one.
settings.register_profile("ci", derandomize=True, database=None, max_examples=100, deadline=None, print_blob=True)
if os.environ.get("CI") == "true":
    settings.load_profile("ci")

PROJECT_ROOT = pathlib.Path(__file__).resolve().parent.parent
SHIPPED_MAPS_DIR = PROJECT_ROOT / "maps"
SHARED_MAPS_DIR = SHIPPED_MAPS_DIR / "course"  # the course's own maps, shipped verbatim


def shipped_maps() -> list[pathlib.Path]:
    return sorted(SHIPPED_MAPS_DIR.glob("*.txt"))


def shared_maps() -> list[pathlib.Path]:
    """The course's own maps (maps/course), which carry no start or goal lines."""
    return sorted(SHARED_MAPS_DIR.glob("*.txt"))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
