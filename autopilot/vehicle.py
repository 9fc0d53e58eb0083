"""The vehicle: the composition root of one simulated PX4-style vehicle behind MAVLink (pure).

It builds the parts and steps them: `handle(link, msg, now_us)` passes one received message to
the MavlinkReceiver; `step(now_us)` runs one physics step (the world and the estimator, then the
land detector, vehicle health (failures, battery, failure detector) and commander at
COMMANDER_RATE_HZ, flight control and physics every step, telemetry when due). Everything that
decides flies on the estimate (`state`): flight control, the land detector, commander, navigator
and telemetry; only crash detection reads the truth (`sim`). What the parts return
to send collects in `outbox` as (link index, message) pairs; link None means every link.
Links are numbered as main opens them: 0 the GCS link, 1 the API link, then --out links. The
commander's and the parameter protocol's events become STATUSTEXT and `events` (for Rerun).
`health` is the HealthInputs the commander's failsafes read (autopilot/vehicle_health.py fills it);
while the MAVLink signal is failed (injected), `handle` drops all but the command that restores it.

The mission and offboard components plug in with `attach_mission` / `attach_offboard`; until
they are attached, MISSION_* messages get MISSION_ACK UNSUPPORTED, mission commands get
COMMAND_ACK UNSUPPORTED, SET_POSITION_TARGET_* are counted and dropped, and the commander
refuses AUTO.MISSION and OFFBOARD with a reason.
"""

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

from autopilot.commander import Commander
from autopilot.commands import Command, CommandDispatcher, Handler
from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.failure.schedule import FailureSpec
from autopilot.flight_area import FlightArea
from autopilot.flight_commands import FlightCommands
from autopilot.flight_control import FlightControl
from autopilot.health_inputs import HealthInputs
from autopilot.land_detector import LandDetector
from autopilot.mavlink_receiver import MavlinkReceiver, Outbound
from autopilot.mission.fence import FenceStore
from autopilot.navigator.geofence import Geofence
from autopilot.navigator.mode import yaw_of
from autopilot.navigator.navigator import Navigator
from autopilot.navigator.sources import MissionSource, OffboardSource
from autopilot.param_protocol import ParamProtocol, Refusal
from autopilot.params import ParamStore
from autopilot.sender_check import SenderCheck
from autopilot.state_estimation import StateEstimation
from autopilot.telemetry.messages import VehicleSnapshot, statustext
from autopilot.telemetry.service import TelemetryService
from autopilot.types import Decision, Event, Home
from autopilot.vehicle_health import VehicleHealth
from sim import vec3
from sim.frames import quat_to_euler
from sim.geodesy import LocalProjection
from sim.mavlink import FlightMode, MavCmd, MAVLinkMessage, MavSeverity, mavlink
from sim.quadrotor import PHYSICS_DT_US, QuadrotorSim, QuadState

COMMANDER_RATE_HZ = 50
_COMMANDER_PERIOD_US = 1_000_000 // COMMANDER_RATE_HZ
_PHYSICS_DT_S = PHYSICS_DT_US * 1e-6
FENCE_STATUS_PERIOD_US = 200_000
"""SYS_STATUS's geofence bits are refreshed at SYS_STATUS's own 5 Hz, not at every commander tick: a check with
GF_PREDICT's stopping point costs as much as a step of the rate loop."""
_MOTORS_OFF = (0.0, 0.0, 0.0, 0.0)
# Armed on the ground the rotors spin at idle, far below hover, as PX4's spool-up idle.
_ROTORS_IDLE = (0.05, 0.05, 0.05, 0.05)
_NAN3 = (math.nan, math.nan, math.nan)
_REQUEST_COMMANDS = frozenset((
    MavCmd.REQUEST_MESSAGE, MavCmd.REQUEST_AUTOPILOT_CAPABILITIES, MavCmd.GET_HOME_POSITION,
    MavCmd.GET_MESSAGE_INTERVAL, MavCmd.SET_MESSAGE_INTERVAL,
))


@dataclass(frozen=True, slots=True)
class LogSample:
    """One row of the autopilot's time series; NaN where a quantity is not controlled.

    Position, velocity, attitude and rates are the truth (what the vehicle did); est_* the estimate."""

    time_us: int
    pos_ned_m: tuple[float, float, float]
    pos_sp_ned_m: tuple[float, float, float]
    vel_ned_mps: tuple[float, float, float]
    vel_sp_ned_mps: tuple[float, float, float]
    q_wxyz: tuple[float, float, float, float]
    euler_deg: tuple[float, float, float]
    rate_frd_radps: tuple[float, float, float]
    rate_sp_frd_radps: tuple[float, float, float]
    rotor_cmd: tuple[float, float, float, float]
    armed: bool
    est_pos_ned_m: tuple[float, float, float]
    est_vel_ned_mps: tuple[float, float, float]


class MissionComponent(MissionSource, Protocol):
    """The mission store, protocol server and executive, as the vehicle talks to them."""

    def on_message(self, msg: MAVLinkMessage, now_us: int) -> list[MAVLinkMessage]:
        """A MISSION_* message; the replies go back on the link it came from."""

    def on_command(self, cmd: Command, now_us: int) -> Decision:
        """MAV_CMD_MISSION_START (accepted: the vehicle then enters AUTO.MISSION) or DO_SET_MISSION_CURRENT."""

    def tick(self, now_us: int) -> list[MAVLinkMessage]:
        """Retransmissions and MISSION_ITEM_REACHED, sent on every link."""

    def mission_current(self, now_us: int) -> MAVLinkMessage:
        """MISSION_CURRENT as it is now (the telemetry stream sends it at its interval)."""


class OffboardComponent(OffboardSource, Protocol):
    def on_message(self, msg: MAVLinkMessage, now_us: int) -> list[MAVLinkMessage]:
        """A SET_POSITION_TARGET_* message; what it returns (a refusal's STATUSTEXT) goes to every link."""


class Vehicle:
    """One simulated PX4-style vehicle behind MAVLink; see the module docstring."""

    def __init__(self, sim: QuadrotorSim, store: ParamStore, origin: LocalProjection, system_id: int,
                 link_rates_hz: list[Mapping[int, float]], ceiling_down_m: float, retransmit_window_us: int,
                 seed: int = 0, flight_area: FlightArea | None = None,
                 failures_at: tuple[FailureSpec, ...] = ()) -> None:
        """`flight_area`: the map's free space, always part of the geofence (None: no walls);
        `failures_at`: `--fail`'s failures."""
        self.sim = sim
        self.store = store
        self.origin = origin
        self.system_id = system_id
        self.flight_control = FlightControl(store, sim.params)
        self.land_detector = LandDetector(store, sim.params)
        self.estimation = StateEstimation(sim.params, store, sim.state, seed)
        state = sim.state
        self.navigator = Navigator(store, ceiling_down_m)
        self.fence_store = FenceStore()
        """The uploaded fence (mission type FENCE): the mission component stores into it, the geofence reads it."""
        self.geofence = Geofence(store, flight_area, self.fence_store, origin, state.pos_ned_m)
        self.commander = Commander(store, Home(state.pos_ned_m, yaw_of(state)), self.navigator, state.time_us,
                                   self.geofence)
        self.home_listeners: list[Callable[[Home], None]] = []
        """Told when DO_SET_HOME moves the home (the mission frames' relative-altitude reference)."""
        self.vehicle_health = VehicleHealth(store, sim, self.estimation, failures_at)
        self._fence_status = self.geofence.status(state)
        """At most FENCE_STATUS_PERIOD_US old: a snapshot is taken whenever anything is sent."""
        self._next_fence_status_us = state.time_us
        self.telemetry = TelemetryService(link_rates_hz, self._snapshot, state.time_us)
        self.param_protocol = ParamProtocol(store, system_id, on_refusal=self._param_refused)
        self._flight_commands = FlightCommands(self.commander, self.navigator, store, origin, self._sensed,
                                               self.set_home, self.geofence)
        self.commands = CommandDispatcher(system_id, 1, self._command_handlers(), self._state_token,
                                          retransmit_window_us, _REQUEST_COMMANDS)
        self.senders = SenderCheck(store)
        self.receiver = MavlinkReceiver(system_id, self.commander, self.commands, self._flight_commands,
                                        self.param_protocol, self.telemetry, self.senders)
        self._mission: MissionComponent | None = None
        self._offboard: OffboardComponent | None = None
        self.setpoint: TrajectorySetpoint | None = None
        self.outbox: list[Outbound] = []
        self.events: list[Event] = []
        self.comm_errors = 0
        """Bad datagrams on all links (set by the process shell); SYS_STATUS.errors_comm reports it."""
        self.epoch_unix_us = 0
        """Unix time at simulated time 0 (set by the process shell); SYSTEM_TIME reports it."""
        self._next_commander_us = state.time_us

    # ----- wiring seams -----------------------------------------------------------------------

    def attach_mission(self, mission: MissionComponent) -> None:
        self._mission = mission
        self._attach()
        self._flight_commands.attach_mission(mission)
        self.telemetry.use_builder(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT,
                                   lambda snap: mission.mission_current(snap.time_us))

    def attach_offboard(self, offboard: OffboardComponent) -> None:
        self._offboard = offboard
        self._attach()

    def _attach(self) -> None:
        self.navigator.attach_sources(self._mission, self._offboard)
        self.receiver.attach(self._mission, self._offboard)

    # ----- what the parts ask of the vehicle --------------------------------------------------

    @property
    def state(self) -> QuadState:
        """The vehicle's state as its estimator knows it (the truth is `sim.state`)."""
        return self.estimation.flown_state

    @property
    def health(self) -> HealthInputs:
        """What the commander's failsafes read of the vehicle's health, as of the last commander tick."""
        return self.vehicle_health.inputs

    @property
    def landed(self) -> bool:
        return self.land_detector.state.landed

    def set_home(self, home: Home) -> None:
        self.commander.set_home(home)
        self.geofence.home_ned_m = home.pos_ned_m
        for listener in self.home_listeners:
            listener(home)
        self.telemetry.send_now(mavlink.MAVLINK_MSG_ID_HOME_POSITION)

    def _sensed(self) -> tuple[QuadState, bool]:
        return self.estimation.flown_state, self.land_detector.state.landed

    def _command_handlers(self) -> dict[int, Handler]:
        t = self.telemetry
        handlers = self._flight_commands.handlers()
        handlers.update({command: t.request_message for command in _REQUEST_COMMANDS})
        handlers[MavCmd.SET_MESSAGE_INTERVAL] = t.set_message_interval
        handlers[MavCmd.GET_MESSAGE_INTERVAL] = t.get_message_interval
        handlers[MavCmd.INJECT_FAILURE] = self.vehicle_health.inject_command
        return handlers

    def _state_token(self) -> tuple[bool, FlightMode]:
        return (self.commander.armed, self.commander.mode)

    def _param_refused(self, refusal: Refusal) -> None:
        self._announce(Event(self.sim.time_us, MavSeverity.WARNING, f"[pm] {refusal.reason}"))

    # ----- input ------------------------------------------------------------------------------

    def handle(self, link: int, msg: MAVLinkMessage, now_us: int) -> None:
        """Act on one received message: the events it raised go to the outbox, then its replies. A refusal's reason
        ("Preflight Fail: ...") thus reaches the sender before the COMMAND_ACK that ends its wait, as PX4 sends it."""
        if not self.vehicle_health.hears(msg):
            return
        replies = self.receiver.handle(link, msg, now_us)
        self._flush_events()
        self.outbox.extend(replies)

    # ----- the step ---------------------------------------------------------------------------

    def step(self, now_us: int) -> None:
        """One physics step ending at now_us + PHYSICS_DT_US.

        The land detector, vehicle health, commander and the mission protocol's timers run at
        COMMANDER_RATE_HZ (PX4 runs its land detector at 50 Hz too; the navigator reaches items, and the
        mission server re-requests every 250 ms, on no finer a clock); flight control and physics every step.
        """
        self.estimation.step(self.sim)
        commander_tick = now_us >= self._next_commander_us
        if commander_tick:
            self._next_commander_us += _COMMANDER_PERIOD_US
            state = self.estimation.flown_state
            self._sense(state, now_us)
            self._run_commander(state, now_us)
            if now_us >= self._next_fence_status_us:
                self._next_fence_status_us = now_us + FENCE_STATUS_PERIOD_US
                self._fence_status = self.geofence.status(state)
        if self.commander.armed and self.setpoint is not None:
            rotors = self.flight_control.update(self.estimation.control_state, self.setpoint, now_us)
        else:
            rotors = _ROTORS_IDLE if self.commander.armed else _MOTORS_OFF
        self.sim.step(rotors, _PHYSICS_DT_S)
        self.telemetry.update(now_us)
        self.outbox.extend(self.telemetry.drain())
        if self.param_protocol.streaming:
            self.outbox.extend((None, msg) for msg in self.param_protocol.tick())
        if self._mission is not None and commander_tick:
            self.outbox.extend((None, msg) for msg in self._mission.tick(now_us))

    def _sense(self, state: QuadState, now_us: int) -> None:
        setpoint = self.setpoint if self.commander.armed else None
        thrust = self.flight_control.snapshot.thrust_norm if setpoint is not None else 0.0
        descent_sp_mps = setpoint.vel_ned_mps[2] if setpoint is not None else 0.0
        self.land_detector.update(state, thrust, descent_sp_mps, now_us)
        self.vehicle_health.update(state, self.commander.armed, now_us, _COMMANDER_PERIOD_US * 1e-6)

    def _run_commander(self, state: QuadState, now_us: int) -> None:
        previous = self.setpoint
        self.setpoint = self.commander.update(state, self.landed, self.sim.crash, now_us, self.health)
        if previous is None and self.setpoint is not None:
            self.flight_control.reset()
        self._flush_events()

    def _flush_events(self) -> None:
        for event in self.vehicle_health.drain_events() + self.commander.drain_events():
            self._announce(event)

    def announce(self, event: Event) -> None:
        """An event from outside the vehicle (the signing policy): a STATUSTEXT on every link."""
        self._announce(event)

    def _announce(self, event: Event) -> None:
        self.events.append(event)
        self.outbox.extend((None, msg) for msg in statustext(int(event.severity), event.text))

    def drain_outbox(self) -> list[Outbound]:
        out, self.outbox = self.outbox, []
        return out

    def drain_events(self) -> list[Event]:
        events, self.events = self.events, []
        return events

    # ----- reporting --------------------------------------------------------------------------

    def _snapshot(self) -> VehicleSnapshot:
        c = self.commander
        landed = self.landed
        return VehicleSnapshot(
            time_us=self.sim.time_us, system_id=self.system_id, state=self.state, armed=c.armed, mode=c.mode,
            landed=landed, failsafe=c.failsafe, crashed=self.sim.crash is not None,
            prearm_ok=c.prearm_failure(landed, self.sim.time_us) is None, home=c.home, origin=self.origin,
            battery=self.vehicle_health.battery.state, failed_sensors=self.vehicle_health.failures.failed_sensors,
            comm_errors=self.comm_errors, orbit=self.navigator.orbit_status,
            estimator=self.estimation.status(), gps=self.estimation.gps,
            epoch_unix_us=self.epoch_unix_us, fence=self._fence_status,
        )

    def log_sample(self) -> LogSample:
        """The current row of the Rerun time series."""
        s = self.sim.state
        sp = self.setpoint
        control = self.flight_control.snapshot
        return LogSample(
            time_us=s.time_us, pos_ned_m=s.pos_ned_m, pos_sp_ned_m=sp.pos_ned_m if sp else _NAN3,
            vel_ned_mps=s.vel_ned_mps, vel_sp_ned_mps=control.vel_sp_ned_mps if sp else _NAN3,
            q_wxyz=s.q_wxyz, euler_deg=vec3.as_vec3(math.degrees(a) for a in quat_to_euler(s.q_wxyz)),
            rate_frd_radps=s.rate_frd_radps, rate_sp_frd_radps=control.rate_sp_frd_radps if sp else _NAN3,
            rotor_cmd=s.rotor_cmd, armed=self.commander.armed,
            est_pos_ned_m=self.estimation.estimate.pos_ned_m, est_vel_ned_mps=self.estimation.estimate.vel_ned_mps,
        )
