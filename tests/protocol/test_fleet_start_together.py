"""StartTogether: the vehicles' trajectories begin at one instant of the shared clock, and a failed vehicle
releases the others instead of leaving them waiting (fake links on one fake clock: the second vehicle's
wait runs inside the first one's, as its thread would while the first pumps)."""

import pytest

from gcs.fleet.flight import GO_AFTER_US, StartTogether
from gcs.flight.flight_link import FlightError

pytestmark = pytest.mark.protocol


class Clock:
    def __init__(self) -> None:
        self.time_us = 0


class FakeLink:
    """wait_until as FlightLink's: pump (the shared clock moves 20 ms, and whatever else happens then happens),
    check, bounded in simulated time."""

    def __init__(self, clock: Clock, on_pump=lambda: None) -> None:
        self.view = clock
        self._on_pump = on_pump

    def wait_until(self, done, timeout_s: float, what: str) -> None:
        deadline_us = self.view.time_us + int(timeout_s * 1e6)
        while not done():
            self.view.time_us += 20_000
            self._on_pump()
            if self.view.time_us > deadline_us:
                raise FlightError(f"timed out waiting for {what}")


def test_every_vehicle_starts_at_the_instant_the_last_one_set():
    clock = Clock()
    together = StartTogether(2)
    started: dict[int, int] = {}

    def second_vehicle_arrives_at_2_s() -> None:
        if clock.time_us == 2_000_000:
            together.waiter(FakeLink(clock))()  # type: ignore[arg-type]
            started[1] = clock.time_us

    together.waiter(FakeLink(clock, second_vehicle_arrives_at_2_s))()  # type: ignore[arg-type]
    started[0] = clock.time_us
    assert together.go_us == 2_000_000 + GO_AFTER_US
    assert started == {0: together.go_us, 1: together.go_us}


def test_a_failed_vehicle_releases_the_waiting_ones_with_a_flight_error():
    clock = Clock()
    together = StartTogether(2)
    together.abandoned = True
    with pytest.raises(FlightError, match="another vehicle's flight failed"):
        together.waiter(FakeLink(clock))()  # type: ignore[arg-type]


def test_a_vehicle_that_never_comes_times_the_wait_out_on_simulated_time():
    together = StartTogether(2)
    with pytest.raises(FlightError, match="the other vehicles to be ready"):
        together.waiter(FakeLink(Clock()))()  # type: ignore[arg-type]
