"""What every ground-station exchange with the vehicle shares (pure, clock-free): who it talks to,
the step timer with its retries, and the outcome.

An exchange (a command, a parameter set, a mission transfer) is driven as MAVSDK drives its
protocol clients: `tick(now_us)` starts it on the first call and afterwards re-sends what the
current step waits on when that step is overdue; `on_message(msg, now_us)` takes every inbound
message. Both return the messages to send. `now_us` is whatever clock the caller runs on; the
flight runs them on the vehicle's simulated time, so a vehicle at 20x and one at 1x see the
same exchange. When `done`, `succeeded` tells the outcome and `error` says what went wrong in
one line.
"""

from dataclasses import dataclass
from typing import TypeAlias

from sim.mavlink import MavComponent, mavlink

Message: TypeAlias = mavlink.MAVLink_message


@dataclass(frozen=True, slots=True)
class Target:
    """Who the exchange talks to (the vehicle) and, when known, who we are (to ignore others' replies)."""

    sysid: int
    compid: int = MavComponent.AUTOPILOT1
    own_sysid: int | None = None
    own_compid: int | None = None

    def is_reply(self, msg: Message) -> bool:
        """msg comes from the vehicle and is addressed to us (or to everyone, or to no one in particular)."""
        if msg.get_srcSystem() != self.sysid or msg.get_srcComponent() != self.compid:
            return False
        if (self.own_sysid, self.own_compid) == (None, None):
            return True
        return (getattr(msg, "target_system", 0) in (0, self.own_sysid)
                and getattr(msg, "target_component", 0) in (0, self.own_compid))


class RetryTimer:
    """One step's wait: `timeout_us` for an answer, then a retry, `retries` times; `progress` starts a step."""

    def __init__(self, timeout_us: int, retries: int) -> None:
        self.timeout_us, self.retries = timeout_us, retries
        self._deadline_us = 0
        self.retries_used = 0

    def progress(self, now_us: int, timeout_us: int | None = None) -> None:
        """An answer came (or the step began): wait afresh, `timeout_us` this once if given, with every retry."""
        self._deadline_us = now_us + (self.timeout_us if timeout_us is None else timeout_us)
        self.retries_used = 0

    def due(self, now_us: int) -> bool:
        """True when the step is overdue: counts a retry and starts its wait."""
        if now_us < self._deadline_us:
            return False
        self.retries_used += 1
        self._deadline_us = now_us + self.timeout_us
        return True

    @property
    def exhausted(self) -> bool:
        return self.retries_used > self.retries


class Exchange:
    """The shared life of an exchange; a subclass says what opens it, what a retry re-sends, and what it handles."""

    def __init__(self, target: Target, timeout_us: int, retries: int) -> None:
        self.target = target
        self._timer = RetryTimer(timeout_us, retries)
        self._started = False
        self.done = False
        self.succeeded = False
        self.error: str | None = None

    def tick(self, now_us: int) -> list[Message]:
        if self.done:
            return []
        if not self._started:
            self._started = True
            self._timer.progress(now_us)
            return self._opening()
        if not self._timer.due(now_us):
            return []
        if self._timer.exhausted:
            self._fail(self._silence())
            return self._after_giving_up()
        return self._retry()

    def _opening(self) -> list[Message]:
        raise NotImplementedError

    def _retry(self) -> list[Message]:
        raise NotImplementedError

    def _silence(self) -> str:
        """The error when every retry went unanswered."""
        return f"no answer from the vehicle after {self._timer.retries} retries"

    def _after_giving_up(self) -> list[Message]:
        """What to tell the vehicle when we stop waiting (nothing, unless the protocol has a way)."""
        return []

    def _fail(self, error: str) -> None:
        self.done, self.succeeded, self.error = True, False, error

    def _succeed(self) -> None:
        self.done, self.succeeded = True, True
