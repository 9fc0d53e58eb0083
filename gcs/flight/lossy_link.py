"""`fly --link-drop PCT --link-jitter MS`: treehop-link's relay, in process on a thread, between the ground
station and the spawned autopilot, so a flight can be proven over a bad radio link.

The autopilot's API link sends to 14540+I, so the relay listens there; the ground station listens on
a free port of its own, which is the relay's destination. The autopilot speaks first (its heartbeat),
so the relay learns it as its peer. LP(d, j) is the same each way, so which direction the relay calls
"up" does not matter.

`--link-outage AT,FOR` adds a total outage of FOR seconds of simulated time, AT seconds after the
flight began following the plan (the mission or the offboard trajectory): the vehicle's failsafes
for a lost setpoint stream and a lost link, and what the ground station makes of them, on demand.
"""

import math
import socket
import threading
from collections.abc import Callable

from gcs.linksim import LinkOptions, Relay, lossy
from gcs.linksim.cli import status_line
from gcs.linksim.relay import Outage
from sim.errors import UserError
from sim.mavlink import px4_ports

LOCALHOST = "127.0.0.1"
JOIN_TIMEOUT_S = 2.0


class LossyLink:
    """The running relay; `url` is where the ground station listens. `close()` stops it and returns its counts."""

    def __init__(self, instance: int, drop_pct: float, jitter_ms: float, seed: int, speedup: float) -> None:
        if not math.isfinite(speedup):
            raise UserError("--link-drop/--link-jitter need a numeric --speedup: the relay delays in simulated time")
        gcs_port = _free_udp_port()
        spec = lossy(drop_pct, jitter_ms)
        self._relay = Relay(LinkOptions(listen=(LOCALHOST, px4_ports(instance).api_remote), to=(LOCALHOST, gcs_port),
                                        up=spec, down=spec, seed=seed, speedup=speedup))
        self.url = f"udpin:{LOCALHOST}:{gcs_port}"
        self.describe = f"LP({drop_pct:g}, {jitter_ms:g}) seed {seed}"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._relay.serve, args=(self._stop,), name="treehop-link", daemon=True)
        self._thread.start()

    def outage(self, sim_s: float) -> None:
        self._relay.outage(sim_s)

    def close(self) -> str:
        self._stop.set()
        self._thread.join(JOIN_TIMEOUT_S)
        counts = status_line(self._relay.status())
        self._relay.close()
        return counts


def _free_udp_port() -> int:
    """A port the kernel says is free now; the ground station binds it a moment later."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((LOCALHOST, 0))
        return probe.getsockname()[1]


def outage_ticker(link: LossyLink, outage: Outage, started_us: Callable[[], int | None],
                  now_us: Callable[[], int]) -> Callable[[], None]:
    """A FlightLink ticker that starts the outage once, `outage.at_s` after `started_us()` (None: not yet)."""
    done = False

    def tick() -> None:
        nonlocal done
        start_us = started_us()
        if done or start_us is None or now_us() < start_us + outage.at_s * 1e6:
            return
        done = True
        link.outage(outage.for_s)

    return tick
