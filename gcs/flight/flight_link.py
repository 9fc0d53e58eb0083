"""The ground station's conversation with one vehicle: waiting on telemetry, commands with ACK and retries.

Waits here are on the wall clock (this is the I/O shell); how long a flight may take is judged on
the vehicle's own simulated time, which telemetry carries.
"""

import math
import time
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from gcs.flight.vehicle_view import VehicleView
from gcs.link.connection import GcsConnection

HEARTBEAT_LOSS_S = 3.0  # what MAVSDK and QGC allow before they call a link lost
LISTEN_GAP_S = 0.5
DRAINED_BELOW_MESSAGES = 8
COMMAND_TRY_TIMEOUT_S = 0.5
COMMAND_RETRIES = 4
_NAN = math.nan

MessageObserver = Callable[[mavlink.MAVLink_message], None]


class FlightError(Exception):
    """The flight failed (link lost, command refused, crash, goal not reached): a clear one-line reason."""


class FlightLink:
    """A connection plus what it has told us of the vehicle (`view`)."""

    def __init__(self, connection: GcsConnection, system_id: int, observers: tuple[MessageObserver, ...] = ()) -> None:
        self.connection = connection
        self.view = VehicleView(wanted_system_id=system_id)
        self._observers = observers
        self.tickers: list[Callable[[], None]] = []  # run after every pump: streams that must not pause
        self._last_heartbeat_wall_s = time.monotonic()
        self._last_pump_wall_s = time.monotonic()
        self._seen_heartbeats = 0

    @property
    def mav(self) -> mavlink.MAVLink:
        return self.connection.mav

    @property
    def target_system(self) -> int:
        assert self.view.system_id is not None, "no vehicle yet"
        return self.view.system_id

    def pump(self, timeout_s: float = 0.01) -> list[mavlink.MAVLink_message]:
        """Receive what is waiting (up to `timeout_s`), update the view, and check the link is alive.

        Returns (and shows the observers) only the vehicle's own messages."""
        received = self.connection.recv(timeout_s)
        for message in received:
            self.view.update(message)
        messages = [m for m in received if m.get_srcSystem() == self.view.wanted_system_id]
        for message in messages:
            for observer in self._observers:
                observer(message)
        for ticker in self.tickers:
            ticker()
        now_s = time.monotonic()
        if now_s - self._last_pump_wall_s > LISTEN_GAP_S:
            # We were busy (planning): what the socket kept is not the whole story, so the wait starts now.
            self._last_heartbeat_wall_s = now_s
        self._last_pump_wall_s = now_s
        if self.view.heartbeats != self._seen_heartbeats:
            self._seen_heartbeats = self.view.heartbeats
            self._last_heartbeat_wall_s = now_s
        elif self.view.system_id is not None and now_s - self._last_heartbeat_wall_s > HEARTBEAT_LOSS_S:
            raise FlightError(f"link lost: no heartbeat from system {self.view.system_id} for {HEARTBEAT_LOSS_S:.0f} s")
        return messages

    def drain(self) -> None:
        """Read what piled up while we were busy (planning), so the next exchange is answered at once.

        Telemetry keeps arriving while we read, so the backlog counts as gone once a read finds no
        more than a few messages: what came in during the previous one."""
        while len(self.pump(0.0)) > DRAINED_BELOW_MESSAGES:
            pass

    def wait_until(self, done: Callable[[], bool], timeout_s: float, what: str) -> None:
        deadline_s = time.monotonic() + timeout_s
        while not done():
            if time.monotonic() > deadline_s:
                raise FlightError(f"timed out after {timeout_s:.0f} s waiting for {what}")
            self.pump(0.02)

    def command(self, command: int, *params: float, what: str) -> None:
        """Send COMMAND_LONG until its COMMAND_ACK arrives; anything but ACCEPTED is a FlightError."""
        padded = (tuple(params) + (_NAN,) * 7)[:7]

        def send(confirmation: int) -> None:
            self.mav.command_long_send(self.target_system, mavlink.MAV_COMP_ID_AUTOPILOT1, command, confirmation, *padded)

        self._until_acked(command, send, what)

    def command_int(self, command: int, frame: int, params: tuple[float, float, float, float], lat_deg: float,
                    lon_deg: float, alt_m: float, what: str) -> None:
        """COMMAND_INT for a global position: latitude and longitude travel as degrees * 1e7 integers, which a
        float COMMAND_LONG parameter (7 digits, about 0.5 m) cannot carry precisely."""

        def send(_: int) -> None:
            self.mav.command_int_send(self.target_system, mavlink.MAV_COMP_ID_AUTOPILOT1, frame, command, 0, 0, *params,
                                      round(lat_deg * 1e7), round(lon_deg * 1e7), alt_m)

        self._until_acked(command, send, what)

    def _until_acked(self, command: int, send: Callable[[int], None], what: str) -> None:
        texts_before = len(self.view.status_texts)
        for confirmation in range(COMMAND_RETRIES):
            send(confirmation)
            result = self._wait_ack(command, COMMAND_TRY_TIMEOUT_S)
            if result is None:
                continue
            if result != mavlink.MAV_RESULT_ACCEPTED:
                name = mavlink.enums["MAV_RESULT"].get(result)
                reason = "; ".join(self.view.status_texts[texts_before:])  # what the vehicle said since
                raise FlightError(f"{what} refused ({name.name if name else result}){': ' + reason if reason else ''}")
            return
        raise FlightError(f"{what}: no COMMAND_ACK after {COMMAND_RETRIES} tries")

    def _wait_ack(self, command: int, timeout_s: float) -> int | None:
        deadline_s = time.monotonic() + timeout_s
        while time.monotonic() < deadline_s:
            for message in self.pump(0.01):
                if message.get_type() == "COMMAND_ACK" and message.command == command:
                    if message.result != mavlink.MAV_RESULT_IN_PROGRESS:
                        return int(message.result)
                    deadline_s = time.monotonic() + 3.0
        return None

    def set_mode(self, main_mode: int, sub_mode: int, what: str) -> None:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.view.armed else 0)
        self.command(mavlink.MAV_CMD_DO_SET_MODE, base, main_mode, sub_mode, what=what)

    def set_param(self, name: str, value: float) -> None:
        """PARAM_SET a float parameter and wait for the echo that carries the value."""
        for _ in range(COMMAND_RETRIES):
            self.mav.param_set_send(self.target_system, mavlink.MAV_COMP_ID_AUTOPILOT1, name.encode(), value,
                                    mavlink.MAV_PARAM_TYPE_REAL32)
            deadline_s = time.monotonic() + COMMAND_TRY_TIMEOUT_S
            while time.monotonic() < deadline_s:
                for message in self.pump(0.01):
                    if message.get_type() == "PARAM_VALUE" and message.param_id == name:
                        if abs(message.param_value - value) > 1e-6 * max(1.0, abs(value)):
                            raise FlightError(f"parameter {name}={value} refused; the vehicle kept {message.param_value}")
                        return
        raise FlightError(f"parameter {name}: no PARAM_VALUE after {COMMAND_RETRIES} tries")
