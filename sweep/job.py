"""One flight of a sweep: what it flies (a plain, picklable record a process pool or a Dask worker gets)."""

from dataclasses import dataclass

from gcs.planner.config import PlannerName
from sim.environment import WindSetting


@dataclass(frozen=True, slots=True)
class FlightJob:
    """The flight's settings. `map_path` is absolute (a worker may run elsewhere in the file system's tree);
    `map_label` is how the config named it, for the results table. `iterations` None: the planner's own count."""

    index: int
    map_path: str
    map_label: str
    seed: int
    mode: str
    vmax_mps: float
    amax_mps2: float
    margin_m: float
    planner: PlannerName
    iterations: int | None
    wind: WindSetting
    vehicle: str
