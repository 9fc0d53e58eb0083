"""The bad-link scenarios of reliability.md section 7, runnable one seed at a time by the suite and tools/soak_link.py.

    figures = run_scenario("mission_500", seed=3, instance=60)   # AssertionError naming what failed

Each run starts a real autopilot (open map, speed-up 10) and a real `treehop-link` between it and
the test's clients, so every scenario crosses real sockets and real processes.
"""

import itertools
import re
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from tests.autopilot_process import running_autopilot
from tests.conftest import SHIPPED_MAPS_DIR
from tests.link_process import LinkClient, LinkProcess, running_link
from tests.link_scenarios import defects, mission, params_commands, receive

OPEN_MAP = SHIPPED_MAPS_DIR / "open.txt"
START = (5.0, 5.0, 1.5)
SPEEDUP = 10.0
RIVAL_SYSTEM = 246
LP_DROP_PCT, LP_JITTER_MS = 20.0, 25.0


@dataclass(frozen=True)
class Scenario:
    """One scenario: its body, the figure the soak table shows, and the relay's options."""

    body: Callable[..., dict]
    figure: str
    clients: int = 1
    link_args: tuple[str, ...] = ()
    wants_stop: bool = False
    kwargs: dict = field(default_factory=dict)
    fails_today: bool = False
    """A requirement the autopilot does not meet yet (see defects.py): in the soak, not yet in the suite."""


SCENARIOS: dict[str, Scenario] = {
    "mission_500": Scenario(mission.lossy_500_items, "max_requests"),
    "abort_silent": Scenario(mission.aborted_upload, "busy_for_s", clients=2, kwargs={"how": "silent"}),
    "abort_cancel": Scenario(mission.aborted_upload, "busy_for_s", clients=2, kwargs={"how": "cancel"}),
    "abort_bad_item": Scenario(mission.aborted_upload, "busy_for_s", clients=2, kwargs={"how": "bad_item"}),
    "competing_count": Scenario(mission.competing_count, "denied", clients=2),
    "parameters": Scenario(params_commands.lossy_parameters, "set_retries"),
    "commands": Scenario(params_commands.lossy_commands, "commands_received", link_args=("--drop-down", "0"),
                         wants_stop=True),
    "reached": Scenario(defects.reached_under_loss, "reached"),
    "request_retransmit": Scenario(defects.request_message_retransmit, "versions", link_args=("--drop", "0")),
    "loiter_nan": Scenario(defects.loiter_time_nan, "result"),
    "timesync": Scenario(defects.timesync, "tc1"),
}


def run_scenario(name: str, seed: int, instance: int, speedup: float = SPEEDUP) -> dict:
    """Run one scenario under LP(20, 25) with `seed` (the relay's seed) at `speedup`; returns its figures."""
    scenario = SCENARIOS[name]
    with running_autopilot(instance, OPEN_MAP, START, speedup=speedup) as ap, \
            running_link(ap, LP_DROP_PCT, LP_JITTER_MS, seed, scenario.link_args) as link:
        clients = [LinkClient(link), LinkClient(link, source_system=RIVAL_SYSTEM)][:scenario.clients]
        try:
            args = [*clients, (ap.system_id, 1), seed]
            if scenario.wants_stop:
                args.append(link.stop)
            figures = scenario.body(*args, **scenario.kwargs)
        except AssertionError as exc:
            # What the machine did to the path, so a soak's table tells a stalled relay or client from the vehicle.
            first, *rest = str(exc).splitlines() or [""]
            raise AssertionError("\n".join([f"{first} [{_path_pauses(link, clients)}]", *rest])) from None
        finally:
            for client in clients:
                client.close()
        return {**figures, "path": _path_pauses(link, clients)}


def _path_pauses(link: LinkProcess, clients: list[LinkClient]) -> str:
    """How far this machine held up the relay (its summary's `late`) and the test's clients, in simulated time."""
    late = re.search(r"late (\d+) ms", link.stop())
    stalled = max(client.stalled_s for client in clients)
    return f"relay late {int(late[1]) / 1e3 if late else 0:.2f} s, client paused {stalled:.2f} s"


FLOOD_PER_S = 20_000


def flood(seed: int, instance: int, seconds: float) -> dict:
    """Scenario 19: FLOOD_PER_S junk datagrams a second for `seconds` at speed-up 1; the loop keeps >= 95% of its
    rate, the heartbeat never pauses over 1.1 s, interleaved commands are answered with p99 under 200 ms."""
    with running_autopilot(instance, OPEN_MAP, START, speedup=1.0) as ap:
        figures = receive.attack(ap, iter(itertools.cycle(receive.junk_datagrams(np.random.default_rng(seed), 3000))),
                                 FLOOD_PER_S, seconds)
    assert figures["rate"] >= 0.95, f"the simulation kept {figures['rate']:.3f} of real time under the flood"
    assert figures["heartbeat_gap_s"] <= 1.1, (f"a {figures['heartbeat_gap_s']} s gap between heartbeats, "
                                               f"{figures['gap_waiting_for_cpu_s']} s of it waiting for a CPU")
    answered, asked = (int(n) for n in figures["acks"].split("/"))
    assert answered == asked, f"only {figures['acks']} commands answered under the flood"
    assert figures["ack_p99_ms"] < 200, f"command ACK p99 {figures['ack_p99_ms']} ms under the flood"
    return figures
