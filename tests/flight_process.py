"""`treehop-gcs fly --spawn-autopilot` as the flight tests run it: a real process, on its own instance."""

import os
import pathlib
import sys

from tests.udp_ports import claim_instance

FLIGHT_ENV = {**os.environ, "MAVLINK20": "1"}


def fly_argv(map_path: pathlib.Path, run_dir: pathlib.Path, instance: int, *extra: str, speedup: float = 20.0,
             mode: str = "mission") -> list[str]:
    claim_instance(instance)
    return [sys.executable, "-m", "gcs", "fly", str(map_path), "--spawn-autopilot", "--speedup", f"{speedup:g}",
            "--instance", str(instance), "--mode", mode, "--run-dir", str(run_dir), *extra]
