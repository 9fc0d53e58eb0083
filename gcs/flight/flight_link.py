"""The ground station's conversation with one vehicle, on the vehicle's clock.

Every wait and every exchange (a command, a parameter set, a mission transfer: the pure state
machines of gcs/link/) runs on the vehicle's simulated time as its telemetry reports it
(`view.time_us`), so a timeout means the same to both sides at any speed-up. This module is the
only part of the flight that reads the wall clock, for what simulated time cannot tell: a vehicle
that went silent (no heartbeat for HEARTBEAT_LOSS_S), one whose clock stopped while it talks, no
heartbeat heard at all, and the speed-up achieved.

Each exchange retries as MAVSDK's clients do (four sends 0.5 s apart, gcs/link/). Over LP(20, 25)
a round trip is lost 36 % of the time, so 1.7 % of exchanges end unanswered, and a flight has a
dozen of them; so, as a MAVSDK application that gets a Timeout checks the vehicle and asks again,
an unanswered command or parameter set counts as done when the telemetry shows it took effect
(the armed bit, the mode) and otherwise starts over, up to EXCHANGE_ATTEMPTS times. A refusal is
an answer and stands. The vehicle acts on a repeated command once, so asking again is safe.
"""

import math
import time
from collections.abc import Callable
from typing import Protocol, TypeVar

from gcs.flight.vehicle_clock import VehicleClock
from gcs.flight.vehicle_view import VehicleView
from gcs.link.command_sender import command_int, command_long
from gcs.link.connection import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from gcs.link.exchange import Message, Target
from gcs.link.param_setter import ParamSetter
from sim.mavlink import FlightMode, MavCmd, MavModeFlag

HEARTBEAT_LOSS_S = 3.0  # what MAVSDK and QGC allow before they call a link lost
STALL_WAIT_S = 5.0
"""Wall seconds a silent vehicle is waited for before the link counts as lost: long enough for a busy machine to
run a stalled autopilot process again (CI's two cores have stopped one for over 3 s)."""
CLOCK_STALL_S = 3.0  # heartbeats, but no telemetry time: the vehicle's clock stopped
LISTEN_GAP_S = 0.5
DRAINED_BELOW_MESSAGES = 8
EXCHANGE_PUMP_S = 0.005
WAIT_PUMP_S = 0.02
HEARTBEAT_PUMP_S = 0.1
EXCHANGE_ATTEMPTS = 3
MIN_SPEEDUP = 0.1  # a vehicle clock estimated slower than this is treated as this slow

MessageObserver = Callable[[Message], None]


class Connection(Protocol):
    """What the flight needs of a link to the vehicle: GcsConnection over UDP, or an in-process one."""

    def send(self, message: Message) -> None: ...

    def recv(self, timeout_s: float) -> list[Message]: ...


class FlightError(Exception):
    """The flight failed (link lost, command refused, crash, goal not reached): a clear one-line reason."""


class LinkLostError(FlightError):
    """No heartbeat from the vehicle for HEARTBEAT_LOSS_S of wall time."""


class Exchange(Protocol):
    done: bool
    succeeded: bool
    error: str | None

    def tick(self, now_us: int) -> list[Message]: ...

    def on_message(self, msg: Message, now_us: int) -> list[Message]: ...


class AnsweredExchange(Exchange, Protocol):
    @property
    def answered(self) -> bool:
        """The vehicle replied (an ACK of any result, a parameter echo), even if it refused."""
        ...


E = TypeVar("E", bound=AnsweredExchange)


class FlightLink:
    """A connection to system `system_id` plus what it has told us of the vehicle (`view`)."""

    def __init__(self, connection: Connection, system_id: int, observers: tuple[MessageObserver, ...] = (),
                 wall_clock_s: Callable[[], float] = time.monotonic) -> None:
        self.connection = connection
        self._wall_clock_s = wall_clock_s
        self.view = VehicleView(wanted_system_id=system_id)
        self.clock = VehicleClock()
        self.target = Target(system_id, own_sysid=GCS_SYSTEM_ID, own_compid=GCS_COMPONENT_ID)
        self._observers = observers
        self.tickers: list[Callable[[], None]] = []  # run after every pump: streams that must not pause
        self.wakers: list[Callable[[], float]] = []
        """Wall seconds until a stream among the tickers sends next: a pump waits no longer than that."""
        now_s = wall_clock_s()
        self._last_heartbeat_wall_s = self._last_pump_wall_s = self._last_time_wall_s = now_s
        self._seen_heartbeats = 0
        self._seen_time_us = 0
        self.on_note: Callable[[str], None] = lambda text: None
        """Where a line for the user goes (the flight's status line): a silence and how it ended."""

    @property
    def now_us(self) -> int:
        """The vehicle's simulated time, as its telemetry last reported it: the clock of every wait."""
        return self.view.time_us

    def estimated_now_us(self, max_ahead_us: float = math.inf) -> int:
        """The vehicle's time now, between its stamps (VehicleClock): what streams it times out on are paced by."""
        return self.clock.now_us(self._wall_clock_s(), max_ahead_us)

    def wall_s_until(self, time_us: int, max_ahead_us: float = math.inf) -> float:
        """Wall seconds until `estimated_now_us(max_ahead_us)` reaches `time_us` (0 if it has)."""
        ahead_us = time_us - self.estimated_now_us(max_ahead_us)
        return max(0.0, ahead_us * 1e-6 / max(self.clock.speedup, MIN_SPEEDUP))

    def wall_s(self) -> float:
        """The monotonic wall clock, to measure the speed-up achieved (never to time a wait)."""
        return self._wall_clock_s()

    def send(self, message: Message) -> None:
        self.connection.send(message)

    def pump(self, timeout_s: float = 0.01) -> list[Message]:
        """Receive what is waiting (up to `timeout_s`), update the view, and check the link is alive.

        Returns (and shows the observers) only the vehicle's own messages."""
        messages = self.listen(timeout_s)
        self._check_alive(self._wall_clock_s())
        return messages

    def listen(self, timeout_s: float) -> list[Message]:
        """`pump` without judging the link: what a wait for a lost link's return uses."""
        received = self.connection.recv(min([timeout_s, *(wake_in_s() for wake_in_s in self.wakers)]))
        stamp_us = self.view.time_us
        for message in received:
            self.view.update(message)
        if self.view.time_us != stamp_us:
            self.clock.on_stamp(self.view.time_us, self._wall_clock_s())
        messages = [m for m in received if m.get_srcSystem() == self.view.wanted_system_id]
        for message in messages:
            for observer in self._observers:
                observer(message)
        for ticker in self.tickers:
            ticker()
        return messages

    def listen_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """`listen` until `done()` or for `timeout_s` of wall time (a lost link brings no vehicle time); whether
        `done()` came."""
        deadline_s = self._wall_clock_s() + timeout_s
        while not done():
            if self._wall_clock_s() > deadline_s:
                return False
            self.listen(WAIT_PUMP_S)
        return True

    def _check_alive(self, now_s: float) -> None:
        if now_s - self._last_pump_wall_s > LISTEN_GAP_S:
            # We were busy (planning): what the socket kept is not the whole story, so the wait starts now.
            self._last_heartbeat_wall_s = self._last_time_wall_s = now_s
        self._last_pump_wall_s = now_s
        if self.view.time_us != self._seen_time_us:
            self._seen_time_us, self._last_time_wall_s = self.view.time_us, now_s
        if self.view.heartbeats != self._seen_heartbeats:
            self._seen_heartbeats, self._last_heartbeat_wall_s = self.view.heartbeats, now_s
        if self.view.system_id is None:
            return
        if now_s - self._last_heartbeat_wall_s > HEARTBEAT_LOSS_S:
            self._hear_out_silence(now_s)
        if now_s - self._last_time_wall_s > CLOCK_STALL_S:
            raise FlightError(f"the vehicle's clock stopped: no telemetry time from system {self.view.system_id} "
                              f"for {CLOCK_STALL_S:.0f} s")

    def _hear_out_silence(self, now_s: float) -> None:
        """No heartbeat for HEARTBEAT_LOSS_S of wall time: a dropped link, or a stalled vehicle process.

        A link that drops leaves the vehicle's clock running, so when its heartbeats return its time has
        moved on by the silence. A process stopped (by a busy machine's scheduler) stops its clock too: it
        comes back with its time moved on by less than HEARTBEAT_LOSS_S, it missed nothing, and the flight
        goes on. Raises LinkLostError for a dropped link, or for a vehicle not back within STALL_WAIT_S."""
        system = self.view.system_id
        silent_s = now_s - self._last_heartbeat_wall_s
        self.on_note(f"no heartbeat from system {system} for {silent_s:.0f} s: waiting for it")
        silent_from_us, heard = self.view.time_us, self.view.heartbeats
        back = self.listen_until(lambda: self.view.heartbeats != heard, STALL_WAIT_S)
        moved_us = self.view.time_us - silent_from_us
        if not back or moved_us >= HEARTBEAT_LOSS_S * 1e6:
            raise LinkLostError(f"link lost: no heartbeat from system {system} for {HEARTBEAT_LOSS_S:.0f} s")
        back_s = self._wall_clock_s()
        self.on_note(f"system {system} is back after {back_s - self._last_heartbeat_wall_s:.1f} s of silence, its "
                     f"clock only {moved_us * 1e-6:.2f} s on (a stalled process, not a lost link): carrying on")
        self._last_heartbeat_wall_s = self._last_time_wall_s = self._last_pump_wall_s = back_s
        self._seen_heartbeats, self._seen_time_us = self.view.heartbeats, self.view.time_us

    def drain(self) -> None:
        """Read what piled up while we were busy (planning), so the next exchange is answered at once.

        Telemetry keeps arriving while we read, so the backlog counts as gone once a read finds no
        more than a few messages: what came in during the previous one."""
        while len(self.pump(0.0)) > DRAINED_BELOW_MESSAGES:
            pass

    def wait_for_heartbeat(self, timeout_s: float, while_waiting: Callable[[], None] = lambda: None) -> bool:
        """Until the vehicle's first heartbeat (wall clock: before it, there is no vehicle time); False on timeout."""
        deadline_s = self._wall_clock_s() + timeout_s
        while self.view.system_id is None:
            while_waiting()
            if self._wall_clock_s() > deadline_s:
                return False
            self.pump(HEARTBEAT_PUMP_S)
        return True

    def wait_until(self, done: Callable[[], bool], timeout_s: float, what: str) -> None:
        """Pump until `done()`; FlightError after `timeout_s` of the vehicle's simulated time."""
        if not self.pump_until(done, timeout_s):
            raise FlightError(f"timed out after {timeout_s:g} s waiting for {what}")

    def pump_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Pump until `done()` or for `timeout_s` of the vehicle's simulated time; whether `done()` came."""
        deadline_us = self.now_us + int(timeout_s * 1e6)
        while not done():
            if self.now_us > deadline_us:
                return False
            self.pump(WAIT_PUMP_S)
        return True

    def run(self, exchange: Exchange, what: str | None = None) -> Exchange:
        """Drive a pure exchange on the vehicle's clock to its end; FlightError with its reason if it failed."""
        for message in exchange.tick(self.now_us):
            self.send(message)
        while not exchange.done:
            for inbound in self.pump(EXCHANGE_PUMP_S):
                for message in exchange.on_message(inbound, self.now_us):
                    self.send(message)
            for message in exchange.tick(self.now_us):
                self.send(message)
        if not exchange.succeeded:
            raise FlightError(f"{what} failed: {exchange.error}" if what else str(exchange.error))
        return exchange

    def run_until_answered(self, new_exchange: Callable[[], E], took_effect: Callable[[], bool] | None = None,
                           what: str | None = None) -> E | None:
        """Exchanges from `new_exchange` until one is answered (FlightError if that one failed) or, after an
        unanswered one, the telemetry shows `took_effect`; FlightError after EXCHANGE_ATTEMPTS silences.
        Returns the exchange that succeeded (None when only its effect was seen)."""
        for attempt in range(1, EXCHANGE_ATTEMPTS + 1):
            exchange = new_exchange()
            try:
                self.run(exchange, what)
                return exchange
            except FlightError as error:
                if exchange.answered:
                    raise
                if attempt == EXCHANGE_ATTEMPTS:
                    raise FlightError(f"{error}, {EXCHANGE_ATTEMPTS} times") from None
            if took_effect is not None and took_effect():
                return None
        return None

    def command(self, command: int, *params: float, what: str, took_effect: Callable[[], bool] | None = None) -> None:
        """COMMAND_LONG until its COMMAND_ACK; anything but ACCEPTED is a FlightError with the vehicle's reason."""
        self.run_until_answered(lambda: command_long(self.target, command, *params, what=what), took_effect)

    def command_int(self, command: int, frame: int, params: tuple[float, float, float, float], lat_deg: float,
                    lon_deg: float, alt_m: float, what: str) -> None:
        """COMMAND_INT for a global position (degrees * 1e7 integers), until its COMMAND_ACK."""
        self.run(command_int(self.target, command, frame, params, lat_deg, lon_deg, alt_m, what=what))

    def set_mode(self, mode: FlightMode, what: str) -> None:
        armed = MavModeFlag.SAFETY_ARMED if self.view.armed else 0
        base = MavModeFlag.CUSTOM_MODE_ENABLED | armed
        main_mode, sub_mode = mode.value
        self.command(MavCmd.DO_SET_MODE, base, main_mode, sub_mode, what=what,
                     took_effect=lambda: self.view.mode is mode)

    def set_param(self, name: str, value: float) -> None:
        """PARAM_SET a float parameter and wait for the echo that carries the value."""
        self.run_until_answered(lambda: ParamSetter(self.target, name, value))
