"""Where a mission item's coordinates are in the map's local NED frame, and whether that is inside the map."""

from dataclasses import dataclass

from sim import vec3
from sim.frames import enu_to_ned
from sim.geodesy import LocalProjection
from sim.mavlink import DEG_E7, GLOBAL_FRAMES, LOCAL_E4, RELATIVE_ALT_FRAMES, MavFrame
from sim.vec3 import Vec3

POSITION_FRAMES = GLOBAL_FRAMES | {MavFrame.LOCAL_NED}


@dataclass(frozen=True, slots=True)
class NedBox:
    """An axis-aligned box in local NED metres."""

    min_ned_m: Vec3
    max_ned_m: Vec3

    @classmethod
    def from_enu(cls, min_enu_m, max_enu_m) -> "NedBox":
        a, b = enu_to_ned(vec3.as_vec3(min_enu_m)), enu_to_ned(vec3.as_vec3(max_enu_m))
        return cls(vec3.minimum(a, b), vec3.maximum(a, b))

    def axis_outside(self, pos_ned_m: Vec3) -> int | None:
        """The first axis (0 north, 1 east, 2 down) on which the point is outside the box, or None."""
        for axis, (v, lo, hi) in enumerate(zip(pos_ned_m, self.min_ned_m, self.max_ned_m, strict=True)):
            if not lo <= v <= hi:
                return axis
        return None


@dataclass(slots=True)
class MissionFrames:
    """Converts item coordinates to local NED about the map origin.

    `projection` is centred on the map origin (its reference altitude is the origin's AMSL
    altitude); relative-altitude frames are relative to `home_alt_amsl_m`, the home's altitude:
    where the vehicle spawned until DO_SET_HOME moves it (`move_home`), as PX4's relative altitudes.
    `bounds` is the map boundary in NED, or None for no boundary check.
    """

    projection: LocalProjection
    home_alt_amsl_m: float
    bounds: NedBox | None = None

    def move_home(self, home_alt_amsl_m: float) -> None:
        self.home_alt_amsl_m = home_alt_amsl_m

    def position_ned_m(self, frame: int, x: int, y: int, z: float) -> tuple[float, float, float]:
        """The NED position in metres of an item's (x, y, z) in `frame` (one of POSITION_FRAMES)."""
        if frame == MavFrame.LOCAL_NED:
            return (x / LOCAL_E4, y / LOCAL_E4, float(z))
        north_m, east_m, _ = self.projection.to_local(x / DEG_E7, y / DEG_E7, self.projection.ref_alt_m)
        return (north_m, east_m, self.down_m(frame, z))

    def down_m(self, frame: int, z: float) -> float:
        """The NED down coordinate in metres of an item altitude `z` in `frame`."""
        if frame == MavFrame.LOCAL_NED:
            return float(z)
        alt_amsl_m = z + self.home_alt_amsl_m if frame in RELATIVE_ALT_FRAMES else z
        return self.projection.ref_alt_m - alt_amsl_m
