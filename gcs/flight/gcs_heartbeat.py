"""The ground station's own HEARTBEAT, once a second of the vehicle's time, as MAVSDK and QGC send theirs.

PX4 times its data-link-loss failsafe (NAV_DLL_ACT after COM_DL_LOSS_T) from the GCS heartbeats
it hears; a ground station that sends none is one the vehicle cannot miss. Paced on the vehicle's
simulated time, so the vehicle hears 1 Hz at any speed-up.
"""

from collections.abc import Callable

from gcs.link.exchange import Message
from sim.mavlink import MavAutopilot, MavState, MavType, mavlink

HEARTBEAT_PERIOD_US = 1_000_000


class GcsHeartbeat:
    """A FlightLink ticker: `tick()` sends a heartbeat when one is due on `clock_us` (the vehicle's time)."""

    def __init__(self, send: Callable[[Message], None], clock_us: Callable[[], int]) -> None:
        self._send = send
        self._clock_us = clock_us
        self._next_due_us: int | None = None
        self.sent = 0

    def tick(self) -> None:
        now_us = self._clock_us()
        if self._next_due_us is not None and now_us < self._next_due_us:
            return
        # After a pause (planning, or the vehicle's time jumped) one heartbeat, not a burst to catch up.
        self._next_due_us = now_us + HEARTBEAT_PERIOD_US
        self.sent += 1
        self._send(mavlink.MAVLink_heartbeat_message(MavType.GCS, MavAutopilot.INVALID, 0, 0, MavState.ACTIVE, 3))
