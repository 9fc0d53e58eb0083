"""FlightLink on the vehicle's clock: waits and exchanges time out in simulated time, whatever the wall
clock does; only a silent vehicle is judged on the (here fake) wall clock."""

import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs.flight.flight_link import (
    CLOCK_STALL_S,
    EXCHANGE_ATTEMPTS,
    HEARTBEAT_LOSS_S,
    STALL_WAIT_S,
    FlightError,
    FlightLink,
    LinkLostError,
)
from gcs.link.command_sender import TIMEOUT_US

pytestmark = pytest.mark.protocol

SYSTEM = 3
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM


def wire(message: mavlink.MAVLink_message, system: int = SYSTEM) -> mavlink.MAVLink_message:
    packed = message.pack(mavlink.MAVLink(None, srcSystem=system, srcComponent=1))
    return mavlink.MAVLink(None).parse_buffer(packed)[0]


def heartbeat(system: int = SYSTEM) -> mavlink.MAVLink_message:
    return wire(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0,
                                                  mavlink.MAV_STATE_STANDBY, 3), system)


class FakeVehicle:
    """A connection whose every read is one telemetry step of `step_us` simulated time (and `wall_step_s` of
    fake wall time); `answer(sent)` may reply to what the ground station sent."""

    def __init__(self, step_us: int, wall_step_s: float = 0.001, clock_runs: bool = True, heartbeats: bool = True):
        self.time_us, self.step_us, self.wall_s = 0, step_us, 100.0
        self.wall_step_s, self.clock_runs, self.heartbeats = wall_step_s, clock_runs, heartbeats
        self.sent: list[tuple[int, mavlink.MAVLink_message]] = []
        self.replies: list[mavlink.MAVLink_message] = []
        self.answer = lambda sent: []

    def send(self, message: mavlink.MAVLink_message) -> None:
        self.sent.append((self.time_us, message))
        self.replies += [wire(m) for m in self.answer(message)]

    def beat(self) -> mavlink.MAVLink_message:
        return heartbeat()

    def recv(self, timeout_s: float) -> list[mavlink.MAVLink_message]:
        self.wall_s += self.wall_step_s
        if self.clock_runs:
            self.time_us += self.step_us
        out = [self.beat()] if self.heartbeats else []
        out.append(wire(mavlink.MAVLink_local_position_ned_message(self.time_us // 1000, 0, 0, 0, 0, 0, 0)))
        out += self.replies
        self.replies = []
        return out


def connected(vehicle: FakeVehicle) -> FlightLink:
    link = FlightLink(vehicle, SYSTEM, wall_clock_s=lambda: vehicle.wall_s)  # type: ignore[arg-type]
    assert link.wait_for_heartbeat(1.0)
    return link


def test_a_wait_times_out_after_its_simulated_seconds_however_little_wall_time_passed() -> None:
    vehicle = FakeVehicle(step_us=250_000, wall_step_s=1e-4)  # 2500x: 5 s of vehicle time in 2 ms of wall time
    link = connected(vehicle)
    start_us = link.now_us
    with pytest.raises(FlightError, match="timed out after 5 s waiting for the moon"):
        link.wait_until(lambda: False, 5.0, "the moon")
    assert 5_000_000 < link.now_us - start_us <= 5_250_000


def test_a_command_is_retried_every_half_simulated_second_until_acknowledged() -> None:
    vehicle = FakeVehicle(step_us=50_000)
    link = connected(vehicle)
    commands = []

    def third_time_lucky(sent):
        if sent.get_type() != "COMMAND_LONG":
            return []
        commands.append(sent)
        return [mavlink.MAVLink_command_ack_message(ARM, mavlink.MAV_RESULT_ACCEPTED, 0, 0, 255, 190)] \
            if len(commands) == 3 else []

    vehicle.answer = third_time_lucky
    link.command(ARM, 1, what="arming")
    assert [c.confirmation for c in commands] == [0, 1, 2]
    sent_at = [t for t, m in vehicle.sent if m.get_type() == "COMMAND_LONG"]
    assert all(TIMEOUT_US <= b - a <= TIMEOUT_US + vehicle.step_us for a, b in zip(sent_at, sent_at[1:], strict=False))


def test_a_refused_command_and_a_silent_one_are_flight_errors_with_the_reason() -> None:
    vehicle = FakeVehicle(step_us=50_000)
    link = connected(vehicle)
    vehicle.answer = lambda sent: [
        mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_CRITICAL, b"Arming denied: not landed"),
        mavlink.MAVLink_command_ack_message(ARM, mavlink.MAV_RESULT_TEMPORARILY_REJECTED, 0, 0, 255, 190)]
    with pytest.raises(FlightError, match=r"^arming refused \(MAV_RESULT_TEMPORARILY_REJECTED\): Arming denied: not"):
        link.command(ARM, 1, what="arming")
    vehicle.answer = lambda sent: []
    with pytest.raises(FlightError, match=f"^take-off: no COMMAND_ACK after 4 tries, {EXCHANGE_ATTEMPTS} times$"):
        link.command(mavlink.MAV_CMD_NAV_TAKEOFF, what="take-off")
    takeoffs = [m for _, m in vehicle.sent if m.get_type() == "COMMAND_LONG"
                and m.command == mavlink.MAV_CMD_NAV_TAKEOFF]
    assert len(takeoffs) == 4 * EXCHANGE_ATTEMPTS


def test_the_parameter_echo_ends_a_set_on_the_vehicle_clock() -> None:
    vehicle = FakeVehicle(step_us=50_000)
    link = connected(vehicle)
    vehicle.answer = lambda sent: [mavlink.MAVLink_param_value_message(sent.param_id.encode(), 2.5, 9, 100, 4)] \
        if sent.get_type() == "PARAM_SET" else []
    with pytest.raises(FlightError, match="MIS_TAKEOFF_ALT=1.25 refused; the vehicle kept 2.5"):
        link.set_param("MIS_TAKEOFF_ALT", 1.25)


def test_another_systems_messages_do_not_reach_the_flight() -> None:
    vehicle = FakeVehicle(step_us=50_000)
    link = connected(vehicle)
    neighbour_position = mavlink.MAVLink_local_position_ned_message(99_000, 5, 5, 5, 0, 0, 0)
    vehicle.replies = [heartbeat(system=7), wire(neighbour_position, system=7)]
    messages = link.pump()
    assert {m.get_srcSystem() for m in messages} == {SYSTEM} and link.view.other_autopilots == {7}
    assert link.view.position.pos_enu_m == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(("clock_runs", "heartbeats", "reason"), [
    (True, False, f"link lost: no heartbeat from system 3 for {HEARTBEAT_LOSS_S:.0f} s"),
    (False, True, f"the vehicle's clock stopped: no telemetry time from system 3 for {CLOCK_STALL_S:.0f} s"),
])
def test_a_silent_vehicle_or_a_stopped_clock_is_noticed_on_the_wall_clock(clock_runs, heartbeats, reason) -> None:
    vehicle = FakeVehicle(step_us=50_000, wall_step_s=0.1)
    link = connected(vehicle)
    vehicle.clock_runs, vehicle.heartbeats = clock_runs, heartbeats
    with pytest.raises(FlightError, match=reason):
        link.wait_until(lambda: False, 60.0, "nothing")


class SilentVehicle(FakeVehicle):
    """FakeVehicle that sends nothing for `silent_reads` reads, its clock going on (a dropped link) or stopped
    (`clock_runs_while_silent` False: its process stalled), wall time going either way."""

    def __init__(self, step_us: int, wall_step_s: float, clock_runs_while_silent: bool) -> None:
        super().__init__(step_us, wall_step_s)
        self.silent_reads, self.clock_runs_while_silent = 0, clock_runs_while_silent

    def recv(self, timeout_s: float) -> list[mavlink.MAVLink_message]:
        if self.silent_reads > 0:
            self.silent_reads -= 1
            self.wall_s += self.wall_step_s
            self.time_us += self.step_us if self.clock_runs_while_silent else 0
            return []
        return super().recv(timeout_s)


def test_a_vehicle_whose_process_stalled_is_waited_for_and_the_flight_goes_on() -> None:
    vehicle = SilentVehicle(step_us=50_000, wall_step_s=0.1, clock_runs_while_silent=False)
    link = connected(vehicle)
    notes: list[str] = []
    link.on_note = notes.append
    start_us = link.now_us
    vehicle.silent_reads = 45  # 4.5 s of wall time
    link.wait_until(lambda: link.now_us > start_us + 2_000_000, 60.0, "two seconds of the vehicle's time")
    assert notes[0] == f"no heartbeat from system {SYSTEM} for {HEARTBEAT_LOSS_S:.0f} s: waiting for it"
    assert notes[1].startswith(f"system {SYSTEM} is back after 4.") and "a stalled process, not a lost link" in notes[1]


def test_a_vehicle_back_with_its_clock_moved_on_by_the_silence_had_lost_its_link() -> None:
    vehicle = SilentVehicle(step_us=50_000, wall_step_s=0.1, clock_runs_while_silent=True)  # 0.5x
    link = connected(vehicle)
    vehicle.silent_reads = 70  # 7 s of wall time, 3.5 s of the vehicle's: back within the wait, yet lost
    with pytest.raises(LinkLostError, match=f"link lost: no heartbeat from system {SYSTEM}"):
        link.wait_until(lambda: False, 600.0, "nothing")
    assert vehicle.silent_reads == 0


def test_a_vehicle_not_back_within_the_stall_wait_is_a_lost_link() -> None:
    vehicle = SilentVehicle(step_us=50_000, wall_step_s=0.1, clock_runs_while_silent=False)
    link = connected(vehicle)
    silent_from_s = vehicle.wall_s
    vehicle.silent_reads = 10_000
    with pytest.raises(LinkLostError, match=f"link lost: no heartbeat from system {SYSTEM}"):
        link.wait_until(lambda: False, 60.0, "nothing")
    assert vehicle.wall_s - silent_from_s == pytest.approx(HEARTBEAT_LOSS_S + STALL_WAIT_S, abs=0.3)
