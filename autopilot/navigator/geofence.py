"""The geofence (pure), as PX4's navigator Geofence: where the vehicle may be, and whether it is about to leave.

The fence is every limit at once: the map's walls and ceiling (always, the FlightArea), the cylinder
around home of GF_MAX_HOR_DIST and GF_MAX_VER_DIST (0: none), and the uploaded fence items: the
vehicle must be inside one inclusion polygon or circle (when there is any) and outside every
exclusion. The uploaded fence applies from the moment an upload is accepted, in flight too (as
PX4, which re-reads its fence when it changes): a vehicle outside the new fence is in breach at once.

`target_problem` checks a commanded position (reposition, goto, orbit, offboard) before it is
flown; `breach` checks the flight each tick: with GF_PREDICT the point where the vehicle would stop
if it braked now (the stop a hold flies, one tick later, plus half a metre for how closely a stop is
tracked), so the breach triggers before the fence and the hold stops short of it. The map's walls are
checked at the position itself (their box already keeps the vehicle's half extents off them): no
target beyond them is ever accepted, and a predicted stop would stop planned paths that turn near a wall.

`status` is what SYS_STATUS's MAV_SYS_STATUS_GEOFENCE bits say (MAVProxy announces them): present while any
limit exists (PX4: an uploaded fence or GF_MAX_HOR_DIST / GF_MAX_VER_DIST > 0; treehop adds the map, whose
walls are a fence that is always on), enabled while GF_ACTION acts on a breach (not 0, "none"), healthy
while `breach` finds none.
"""

import math
from dataclasses import dataclass

from autopilot.control.braking import Braking
from autopilot.flight_area import FlightArea
from autopilot.mission.fence import Fence, FenceStore, GeoPoint
from autopilot.types import ParamReader, Vec3
from sim.geodesy import LocalProjection
from sim.quadrotor import QuadState

_CIRCLE_SAMPLES = 16
"""Points around an orbit's circle checked against the uploaded fence."""
_TICK_S = 0.02
"""The commander's period: the stop a breach starts begins one tick later."""
_TRACKING_MARGIN_M = 0.5
"""How far past its stopping point a braking vehicle may still go (the stop is tracked within about 0.3 m)."""

_NO_ACTION = 0
"""GF_ACTION 0: a breach is not acted on."""

_Polygon = tuple[bool, tuple[tuple[float, float], ...]]
_Circle = tuple[bool, tuple[float, float], float]


@dataclass(frozen=True, slots=True)
class GeofenceStatus:
    """SYS_STATUS's geofence bits."""

    present: bool
    enabled: bool
    healthy: bool


class Geofence:
    """`home_ned_m` is where the horizontal and vertical limits count from (DO_SET_HOME moves it)."""

    def __init__(self, params: ParamReader, area: FlightArea | None, fences: FenceStore, origin: LocalProjection,
                 home_ned_m: Vec3) -> None:
        self._params = params
        self._area = area
        self._fences = fences
        self._origin = origin
        self.home_ned_m = home_ned_m
        self._projected_of: Fence | None = None
        self._polygons: tuple[_Polygon, ...] = ()
        self._circles: tuple[_Circle, ...] = ()

    # ----- commanded positions --------------------------------------------------------------

    def point_problem(self, pos_ned_m: Vec3) -> str | None:
        """Why a target is outside the fence, or None. NaN coordinates (keep the present value) are not checked."""
        return self.circle_problem(pos_ned_m, 0.0)

    def circle_problem(self, centre_ned_m: Vec3, radius_m: float) -> str | None:
        """Why a horizontal circle around the centre leaves the fence, or None."""
        if self._area is not None:
            outside = self._area.circle_problem(centre_ned_m, radius_m)
            if outside is not None:
                return outside
        n, e, _ = centre_ned_m
        if math.isnan(n) or math.isnan(e):
            return self._limits_problem(centre_ned_m, 0.0)
        limits = self._limits_problem(centre_ned_m, radius_m)
        if limits is not None:
            return limits
        points = [(n, e)] if radius_m <= 0.0 else [
            (n + radius_m * math.cos(a), e + radius_m * math.sin(a))
            for a in (2.0 * math.pi * k / _CIRCLE_SAMPLES for k in range(_CIRCLE_SAMPLES))
        ]
        for point in points:
            outside = self._uploaded_problem(point)
            if outside is not None:
                return outside
        return None

    # ----- the flight -----------------------------------------------------------------------

    def breach(self, state: QuadState) -> str | None:
        """Why the vehicle is (or, with GF_PREDICT, is about to be) outside the fence, or None."""
        problem = self._walls_problem(state.pos_ned_m)
        if problem is None:
            at = self._stopping_point(state) if int(self._params.get("GF_PREDICT")) == 1 else state.pos_ned_m
            problem = self._limits_problem(at, 0.0) or self._uploaded_problem((at[0], at[1]))
        return None if problem is None else f"Geofence breached: {problem}"

    def status(self, state: QuadState) -> GeofenceStatus:
        self._project()
        present = (self._area is not None or bool(self._polygons) or bool(self._circles)
                   or self._params.get("GF_MAX_HOR_DIST") > 0.0 or self._params.get("GF_MAX_VER_DIST") > 0.0)
        enabled = present and int(self._params.get("GF_ACTION")) != _NO_ACTION
        return GeofenceStatus(present, enabled, not present or self.breach(state) is None)

    def _stopping_point(self, state: QuadState) -> Vec3:
        acc = max(self._params.get("TH_BRAKE_ACC"), self._params.get("MPC_ACC_HOR"))
        stop = Braking(state.pos_ned_m, state.vel_ned_mps, state.acc_ned_mps2, acc,
                       self._params.get("MPC_JERK_AUTO"), state.time_us).stop_ned_m
        v = state.vel_ned_mps
        speed = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
        ahead_s = _TICK_S + (_TRACKING_MARGIN_M / speed if speed > 0.1 else 0.0)
        return (stop[0] + v[0] * ahead_s, stop[1] + v[1] * ahead_s, stop[2] + v[2] * ahead_s)

    def _walls_problem(self, pos_ned_m: Vec3) -> str | None:
        """The map's walls and ceiling at the flown position (the ground is no fence: a landing sinks onto it)."""
        if self._area is None:
            return None
        n, e, d = pos_ned_m
        return self._area.point_problem((n, e, min(d, self._area.box.max_ned_m[2])))

    # ----- the parts of the fence -----------------------------------------------------------

    def _limits_problem(self, pos_ned_m: Vec3, radius_m: float) -> str | None:
        max_hor, max_ver = self._params.get("GF_MAX_HOR_DIST"), self._params.get("GF_MAX_VER_DIST")
        n, e, d = pos_ned_m
        hn, he, hd = self.home_ned_m
        if max_hor > 0.0 and not (math.isnan(n) or math.isnan(e)):
            distance = math.hypot(n - hn, e - he) + radius_m
            if distance > max_hor:
                return f"{distance - max_hor:.1f} m beyond GF_MAX_HOR_DIST ({max_hor:g} m from home)"
        if max_ver > 0.0 and not math.isnan(d) and hd - d > max_ver:
            return f"{hd - d - max_ver:.1f} m above GF_MAX_VER_DIST ({max_ver:g} m above home)"
        return None

    def _uploaded_problem(self, ne_m: tuple[float, float]) -> str | None:
        self._project()
        zones = self._containing(ne_m)
        if any(not inclusion and contains for inclusion, contains in zones):
            return "inside an exclusion zone of the uploaded fence"
        inclusions = [contains for inclusion, contains in zones if inclusion]
        if inclusions and not any(inclusions):
            return "outside the uploaded fence's inclusion zones"
        return None

    def _containing(self, ne_m: tuple[float, float]) -> list[tuple[bool, bool]]:
        """(inclusion, contains the point) for every uploaded zone."""
        zones = [(inclusion, _in_polygon(ne_m, vertices)) for inclusion, vertices in self._polygons]
        zones += [(inclusion, math.dist(ne_m, centre) <= radius) for inclusion, centre, radius in self._circles]
        return zones

    def _project(self) -> None:
        fence = self._fences.fence
        if fence is self._projected_of:
            return
        self._polygons = tuple((p.inclusion, tuple(map(self._ne, p.vertices))) for p in fence.polygons)
        self._circles = tuple((c.inclusion, self._ne(c.centre), c.radius_m) for c in fence.circles)
        self._projected_of = fence

    def _ne(self, point: GeoPoint) -> tuple[float, float]:
        n, e, _ = self._origin.to_local(point.lat_deg, point.lon_deg, 0.0)
        return (n, e)


def _in_polygon(ne_m: tuple[float, float], vertices: tuple[tuple[float, float], ...]) -> bool:
    """Even-odd ray casting towards +east."""
    n, e = ne_m
    inside = False
    for (n1, e1), (n2, e2) in zip(vertices, vertices[1:] + vertices[:1], strict=True):
        if (n1 > n) != (n2 > n) and e < e1 + (n - n1) * (e2 - e1) / (n2 - n1):
            inside = not inside
    return inside
