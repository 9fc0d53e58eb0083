"""Shared fixtures. MAVLINK20 is set here, before any test module imports pymavlink."""

import os

os.environ["MAVLINK20"] = "1"

import pathlib

import numpy as np
import pytest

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
