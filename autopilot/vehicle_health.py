"""VehicleHealth: the injected failures, the battery and the failure detector wired onto one vehicle (pure).

    health = VehicleHealth(store, sim, estimation, failures_at=[parse_failure("gps:off@30")])
    health.inject_command(cmd, now_us) -> Decision   # MAV_CMD_INJECT_FAILURE (SYS_FAILURE_EN gates it)
    health.update(state, armed, now_us, dt_s)        # at the commander's rate, before the commander runs
    health.inputs -> HealthInputs                    # what the commander's failsafes read
    health.battery.state ; health.failures ; health.hears(msg) ; health.drain_events()

Each update: the failures whose `--fail` time has come are injected; a changed set of failures
is applied to the sensors (sim.sensors faults) and the motors (QuadrotorSim.set_motor_failed);
the battery monitor draws the rotors' current; the failure detector reads the estimated
attitude; HealthInputs is rebuilt from them and the estimator's position validity
(ESTIMATOR_STATUS's POS_HORIZ_ABS and POS_VERT_ABS). Every injection, its clearing, a refusal,
a battery warning and a tripped failure detector is an event (a STATUSTEXT).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from autopilot.commands import Command
from autopilot.estimator import EstimatorFlags
from autopilot.failure.detector import FailureDetector
from autopilot.failure.injection import Failures, unit_name
from autopilot.failure.schedule import FailureSchedule, FailureSpec
from autopilot.health_inputs import HealthInputs
from autopilot.params import ParamStore
from autopilot.state_estimation import StateEstimation
from autopilot.telemetry.battery import BatteryMonitor
from autopilot.types import Decision, Event
from sim.mavlink import FailureType, FailureUnit, MavCmd, MAVLinkMessage, MavResult, MavSeverity, mavlink
from sim.quadrotor import BatteryPack, QuadrotorSim, QuadState
from sim.sensors import FAULTY_SENSORS

_COMMAND_IDS = (mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT)


def _rounded(value: float) -> int:
    """PX4 reads INJECT_FAILURE's parameters as (int)(p + 0.5); an unset (NaN) one is 0."""
    return 0 if math.isnan(value) else int(value + 0.5)


class VehicleHealth:
    def __init__(self, store: ParamStore, sim: QuadrotorSim, estimation: StateEstimation,
                 failures_at: Iterable[FailureSpec] = ()) -> None:
        self._store = store
        self._sim = sim
        self._estimation = estimation
        self.failures = Failures()
        self.schedule = FailureSchedule(tuple(failures_at))
        self.battery = BatteryMonitor(BatteryPack(sim.params.battery), store, sim.params.hover_cmd)
        self.detector = FailureDetector(store)
        self.inputs = HealthInputs()
        self._applied_version = 0
        self._events: list[Event] = []

    def inject_command(self, cmd: Command, now_us: int) -> Decision:
        """MAV_CMD_INJECT_FAILURE as PX4 serves it: DENIED while SYS_FAILURE_EN is 0, else the injection."""
        if self._store.get("SYS_FAILURE_EN") != 1:
            return self._said(Decision(MavResult.DENIED, "Failure injection disabled: set SYS_FAILURE_EN to 1"),
                              now_us)
        unit, kind, instance = (_rounded(cmd.params[i]) for i in range(3))
        return self._inject(unit, kind, instance, now_us)

    def hears(self, msg: MAVLinkMessage) -> bool:
        """False while the MAVLink signal is failed, for everything but the INJECT_FAILURE that restores it."""
        if not self.failures.link_silenced:
            return True
        return msg.get_msgId() in _COMMAND_IDS and msg.command == MavCmd.INJECT_FAILURE

    def update(self, state: QuadState, armed: bool, now_us: int, dt_s: float) -> None:
        for spec in self.schedule.due(now_us):
            self._inject(spec.unit, spec.kind, spec.instance, now_us)
        if self.failures.version != self._applied_version:
            self._apply()
        battery = self.battery.update(self._sim.rotor_output, dt_s, self.failures.battery, now_us)
        detector = self.detector.update(state.q_wxyz, armed, now_us)
        self._events.extend(e for e in (battery, detector) if e is not None)
        flags = self._estimation.status().flags
        b = self.battery.state
        self.inputs = HealthInputs(
            battery_warning=b.warning, battery_remaining_frac=b.remaining_frac,
            horizontal_position_valid=EstimatorFlags.POS_HORIZ_ABS in flags,
            vertical_position_valid=EstimatorFlags.POS_VERT_ABS in flags,
            attitude_failure=self.detector.attitude_failure, failed_sensors=self.failures.failed_sensors,
        )

    def drain_events(self) -> list[Event]:
        events, self._events = self._events, []
        return events

    def _inject(self, unit: int, kind: int, instance: int, now_us: int) -> Decision:
        decision = self.failures.inject(unit, kind, instance)
        if decision.accepted:
            name = unit_name(FailureUnit(unit))
            which = f" {instance}" if instance else ""
            cleared = FailureType(kind) is FailureType.OK
            text = f"Failure cleared: {name}{which}" if cleared else \
                f"Failure injected: {name}{which} {FailureType(kind).name.lower()}"
            self._events.append(Event(now_us, MavSeverity.INFO if cleared else MavSeverity.WARNING, text))
        return self._said(decision, now_us)

    def _said(self, decision: Decision, now_us: int) -> Decision:
        if not decision.accepted:
            self._events.append(Event(now_us, MavSeverity.CRITICAL, decision.reason or "refused"))
        return decision

    def _apply(self) -> None:
        self._applied_version = self.failures.version
        sensors = self._estimation.sensors
        for name in FAULTY_SENSORS:
            sensors.set_fault(name, self.failures.sensor_fault(name))
        off = self.failures.motors_off
        for index in range(len(self._sim.rotor_output)):
            self._sim.set_motor_failed(index, index in off)
