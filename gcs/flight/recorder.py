"""What the ground station keeps of a flight: every position report, and the phases' simulated times."""

import math
from dataclasses import dataclass, field

import numpy as np

from gcs.flight.vehicle_view import PositionSample
from sim.frames import ned_to_enu
from sim.mavlink import MavComponent, mavlink


@dataclass(slots=True)
class FlightRecord:
    """The flown path (ENU, on the autopilot's clock) and when each phase began (simulated microseconds)."""

    positions: list[PositionSample] = field(default_factory=list)
    takeoff_start_us: int | None = None
    follow_start_us: int | None = None
    follow_end_us: int | None = None
    landing_start_us: int | None = None
    landed_us: int | None = None
    interrupted_us: int | None = None  # when the user stopped the flight (Ctrl-C)
    takeoff_wall_s: float | None = None  # monotonic wall clock, to measure the speed-up achieved
    landed_wall_s: float | None = None
    events: list[tuple[int, str]] = field(default_factory=list)

    def observe(self, msg: mavlink.MAVLink_message) -> None:
        """A FlightLink observer: keeps every LOCAL_POSITION_NED from the autopilot."""
        if msg.get_type() == "LOCAL_POSITION_NED" and msg.get_srcComponent() == MavComponent.AUTOPILOT1:
            time_us = int(msg.time_boot_ms) * 1000
            if not self.positions or time_us > self.positions[-1].time_us:
                self.positions.append(
                    PositionSample(time_us, ned_to_enu((msg.x, msg.y, msg.z)), ned_to_enu((msg.vx, msg.vy, msg.vz))))

    def closest_approach_us(self, point_enu_m: np.ndarray, since_us: int, until_us: int) -> int:
        """The time of the recorded position nearest `point_enu_m` (ENU metres) from `since_us` to `until_us`
        (`until_us` when none was recorded then)."""
        window = [p for p in self.positions if since_us <= p.time_us <= until_us]
        if not window:
            return until_us
        return min(window, key=lambda p: math.dist(p.pos_enu_m, point_enu_m)).time_us

    def event(self, time_us: int, text: str) -> None:
        self.events.append((time_us, text))
