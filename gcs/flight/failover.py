"""What the vehicle did on its own: it left the mode the flight put it in (a PX4 failsafe), or the link was lost.

PX4 leaves OFFBOARD for a hold once no setpoint came for COM_OF_LOSS_T, and runs NAV_DLL_ACT
(hold, return, land) once no GCS heartbeat came for COM_DL_LOSS_T. The ground station learns of
it from the heartbeat's mode and the STATUSTEXTs that reach it; `Failover` says it in one line
and as summary.json's `failover`. `FailoverWatch` notices the mode change while the flight flies
a mode; the vehicle's time jumping (nothing heard for a while) is the lost link's trace.
"""

import math
from dataclasses import asdict, dataclass

from gcs.flight.vehicle_view import VehicleView
from sim.frames import ned_to_enu
from sim.mavlink import FlightMode, MavLandedState

LINK_GAP_NOTED_US = 1_000_000
"""A stretch of the vehicle's time with nothing heard from it that the report mentions."""
QUOTED_TEXTS = 3
_WHAT_MODES_DO = {FlightMode.LOITER: "holds", FlightMode.RTL: "returns", FlightMode.LAND: "lands"}


@dataclass(frozen=True, slots=True)
class Failover:
    """The vehicle left `left` for `mode` (None: the link never came back to tell) at `at_s` of its time."""

    left: str
    mode: str | None
    at_s: float
    link_gap_s: float
    """The longest stretch of the vehicle's time without a message from it, up to the report (0 when short)."""
    vehicle_said: tuple[str, ...]
    link_lost: bool = False
    """The ground station declared the link lost (no heartbeat for its timeout) before this."""
    armed: bool = True
    on_ground: bool = False
    from_home_m: float | None = None
    """Horizontal distance from home when reported (a return that already ended shows as landed near it)."""

    def line(self) -> str:
        gap = f" after {self.link_gap_s:.1f} s of its time without the link" if self.link_gap_s else ""
        said = f"; it said: {' / '.join(self.vehicle_said)}" if self.vehicle_said else ""
        if self.mode is None:
            return f"link lost in {self.left} at {self.at_s:.1f} s and not regained; what the vehicle did is unknown"
        lost = "link lost, then regained: " if self.link_lost else ""
        where = ("on the ground" if self.on_ground else "in the air") + ("" if self.armed else ", disarmed")
        if self.from_home_m is not None:
            where += f", {self.from_home_m:.1f} m from home"
        if self.mode == self.left:
            return f"{lost}the vehicle kept {self.left}{gap} (at {self.at_s:.1f} s, {where}){said}"
        return (f"{lost}the vehicle left {self.left} for {self.mode} ({_doing(self.mode)}) at {self.at_s:.1f} s"
                f"{gap}, {where}{said}")

    def as_dict(self) -> dict:
        fields = asdict(self)
        fields["vehicle_said"] = list(self.vehicle_said)
        return fields


def _doing(mode: str) -> str:
    known = next((what for m, what in _WHAT_MODES_DO.items() if m.name == mode), None)
    return f"it {known}" if known else "its own choice"


class VehicleFailoverError(Exception):
    """The vehicle failed over while the flight flew a mode; `failover` says what it did."""

    def __init__(self, failover: Failover) -> None:
        super().__init__(failover.line())
        self.failover = failover


class FailoverWatch:
    """Watches one mode of the flight: `check()` after every pump raises VehicleFailoverError once the vehicle,
    having shown `mode` in its heartbeat, shows another."""

    def __init__(self, view: VehicleView, mode: FlightMode | None) -> None:
        self._view = view
        self.mode = mode
        self._engaged = False
        self._texts_from = len(view.status_texts)
        self._last_time_us = view.time_us
        self.longest_gap_us = 0

    def observe(self) -> None:
        """Note how far the vehicle's time moved since the last look (a jump is a stretch with nothing heard)."""
        view = self._view
        self.longest_gap_us = max(self.longest_gap_us, view.time_us - self._last_time_us)
        self._last_time_us = view.time_us

    def check(self) -> None:
        self.observe()
        mode = self._view.mode
        if mode is self.mode:
            self._engaged = True
        elif self._engaged:
            raise VehicleFailoverError(self.report())

    def report(self, link_lost: bool = False, regained: bool = True) -> Failover:
        """What the vehicle shows now (`regained` False: the link never came back, so nothing is known)."""
        view = self._view
        gap_us = self.longest_gap_us if self.longest_gap_us >= LINK_GAP_NOTED_US else 0
        said = tuple(view.status_texts[self._texts_from:][-QUOTED_TEXTS:])
        now = _mode_name(view.mode, view.custom_mode) if regained else None
        left = _mode_name(self.mode, view.custom_mode)
        return Failover(left, now, view.time_us * 1e-6, round(gap_us * 1e-6, 3), said, link_lost, view.armed,
                        view.landed_state == MavLandedState.ON_GROUND, _from_home_m(view))


def _from_home_m(view: VehicleView) -> float | None:
    if view.home is None or view.position is None:
        return None
    home_enu_m = ned_to_enu(view.home.pos_ned_m)
    return round(math.hypot(view.position.pos_enu_m[0] - home_enu_m[0], view.position.pos_enu_m[1] - home_enu_m[1]), 2)


def _mode_name(mode: FlightMode | None, custom_mode: int) -> str:
    return mode.name if mode is not None else f"custom mode {custom_mode:#x}"
