"""The flight, step by step, as a MAVLink ground station flies a PX4 vehicle.

Ready (heartbeat, health, home) -> upload the mission and read it back (mission mode) -> the pre-arm
checks pass (or 5 s of waiting: the refusal then says why) -> arm ->
take off to the start -> fly (AUTO.MISSION, or OFFBOARD streaming the trajectory) -> land at the
goal -> disarmed.
Every wait is bounded in the vehicle's simulated time (FlightLink's clock); a failure raises
FlightError with the reason. Each warning the vehicle sends is shown as it arrives; a failsafe
("Failsafe activated: ...") ends the flight there, with the failsafe as the reason.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gcs.flight.failover import FailoverWatch
from gcs.flight.flight_link import FlightError, FlightLink
from gcs.flight.mission_sync import download_mission, upload_mission
from gcs.flight.offboard_stream import OffboardStream
from gcs.flight.recorder import FlightRecord
from gcs.flight.status_line import StatusLine
from gcs.trajectory.types import Trajectory
from sim.mavlink import FlightMode, MavCmd, MavLandedState, MavSeverity, MissionItem, mavlink

READY_TIMEOUT_S = 20.0
ARMABLE_WAIT_S = 5.0
"""How long the vehicle's pre-arm checks may take to pass before arming is asked anyway: a refusal then names its
reason ("Preflight Fail: ..."), where a longer wait would only time out without one."""
TAKEOFF_TOLERANCE_M = 0.15
SETTLED_SPEED_MPS = 0.2
OFFBOARD_PRIME_US = 1_000_000  # PX4 wants a live stream before it accepts OFFBOARD
STREAM_MAX_AHEAD_US = 100_000
"""How far past the vehicle's last stamp the stream may sample the trajectory. A setpoint carries the trajectory at
that instant, so while the autopilot's process stalls the stream runs ahead of the vehicle by this much: at 0.5 s
(once the cap) a stalled autopilot woke to a setpoint 1 m down the path, and cut a forest corner into a tree. 100 ms
is 0.2 m at 2 m/s, and longer than the gap between stamps (some 30 a second) over LP(20, 25) but for about one in
a hundred, three lost in a row: then the stream waits for the next stamp, well within COM_OF_LOSS_T."""
LANDED_TIMEOUT_S = 60.0
FLIGHT_TIME_ALLOWANCE = 1.5  # the flight may take this times the plan's duration, plus the slack below
FLIGHT_TIME_SLACK_US = 30_000_000


@dataclass(frozen=True, slots=True)
class FlightInputs:
    """What the procedure flies: the mission items and the timed trajectory (ENU), with home and goal."""

    mission_items: list[MissionItem]
    trajectory: Trajectory
    home_enu_m: np.ndarray
    goal_enu_m: np.ndarray
    mode: str  # "mission" or "offboard"

    @property
    def duration_us(self) -> int:
        return int(self.trajectory.duration_s * 1e6)

    @property
    def start_enu_m(self) -> np.ndarray:
        return self.trajectory.pos_enu_m[0]


# Streams the ground station does not read. At 20x they are thousands of datagrams a second, which
# would only delay the ones it does read; it turns them off on its own link, as MAVSDK and QGC set rates.
UNREAD_STREAMS = (
    mavlink.MAVLINK_MSG_ID_ATTITUDE, mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, mavlink.MAVLINK_MSG_ID_HIGHRES_IMU, mavlink.MAVLINK_MSG_ID_GPS_RAW_INT,
    mavlink.MAVLINK_MSG_ID_VFR_HUD,
    mavlink.MAVLINK_MSG_ID_ALTITUDE, mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, mavlink.MAVLINK_MSG_ID_BATTERY_STATUS,
)
STREAM_DISABLED = -1


def wait_until_ready(link: FlightLink, start_enu_m: np.ndarray) -> None:
    """Heartbeat, health, home and a position, with the vehicle standing below the start."""
    link.wait_until(lambda: link.view.system_id is not None, READY_TIMEOUT_S, "a vehicle heartbeat")
    view = link.view
    for message_id in UNREAD_STREAMS:
        link.command(MavCmd.SET_MESSAGE_INTERVAL, message_id, STREAM_DISABLED,
                     what=f"turning off stream {message_id}")
    # Asked once, unacknowledged: HOME_POSITION also streams, and the wait below is for either.
    link.send(mavlink.MAVLink_command_long_message(link.target.sysid, link.target.compid,
                                                   MavCmd.REQUEST_MESSAGE, 0,
                                                   mavlink.MAVLINK_MSG_ID_HOME_POSITION, *([math.nan] * 6)))
    link.wait_until(lambda: view.sensors_healthy and view.home is not None and view.position is not None,
                    READY_TIMEOUT_S, "vehicle health, home and position")
    assert view.position is not None  # the wait above returns only once a position has arrived
    at = np.asarray(view.position.pos_enu_m)
    if np.hypot(*(at[:2] - start_enu_m[:2])) > 0.5:
        raise FlightError(f"the vehicle is at ({at[0]:.2f}, {at[1]:.2f}, {at[2]:.2f}), not below the plan's start "
                          f"({start_enu_m[0]:.2f}, {start_enu_m[1]:.2f}, {start_enu_m[2]:.2f}): start the autopilot "
                          f"with --start")


class FlightProcedure:
    def __init__(self, link: FlightLink, inputs: FlightInputs, record: FlightRecord, status: StatusLine) -> None:
        self.link = link
        self.view = link.view
        self.inputs = inputs
        self.record = record
        self.status = status
        self._events_shown = 0
        self.watch: FailoverWatch | None = None
        """The mode the flight is flying, watched for the vehicle leaving it on its own."""
        self.before_follow: Callable[[], None] = lambda: None
        """Run in OFFBOARD just before the trajectory's t = 0 (several vehicles: wait to start together)."""

    def watch_at_loss(self) -> FailoverWatch:
        """The watch a lost link is reported against: the flown mode's, or one of the mode the vehicle was in."""
        return self.watch if self.watch is not None else FailoverWatch(self.view, self.view.mode)

    def run(self) -> None:
        offboard = self.inputs.mode == "offboard"
        if not offboard:
            self.sync_mission()
        self.arm_and_take_off()
        if offboard:
            self.fly_offboard()
        else:
            self.fly_mission()
        self.land_and_disarm()

    def _note(self, text: str) -> None:
        self.record.event(self.view.time_us, text)
        self.status.event(text)

    def _check_crash(self) -> None:
        """Show the vehicle's new warnings; a collision or a failsafe ends the flight."""
        for event in self.view.events[self._events_shown:]:
            if event.severity <= MavSeverity.WARNING:
                self.status.event(f"vehicle: {event.text}")
        self._events_shown = len(self.view.events)
        if self.view.crash_reports:
            raise FlightError(f"the autopilot reported a collision: {self.view.crash_reports[0]}")
        if self.view.failsafe_reports:
            raise FlightError(f"the vehicle failed safe: {self.view.failsafe_reports[0]}")

    def sync_mission(self) -> None:
        items = self.inputs.mission_items
        upload_mission(self.link, items)
        downloaded = download_mission(self.link)
        if len(downloaded) != len(items):
            raise FlightError(f"the mission read back has {len(downloaded)} items, not the {len(items)} uploaded")
        differing = [a.seq for a, b in zip(downloaded, items, strict=True) if a.wire_fields() != b.wire_fields()]
        if differing:
            raise FlightError(f"the mission read back differs from the one uploaded, first at item {differing[0]}")
        self._note(f"mission of {len(items)} items uploaded and read back identical")

    def arm_and_take_off(self) -> None:
        link = self.link
        takeoff_height_m = float(self.inputs.start_enu_m[2] - self.inputs.home_enu_m[2])
        link.set_param("MIS_TAKEOFF_ALT", takeoff_height_m)
        link.pump_until(lambda: self.view.armable, ARMABLE_WAIT_S)
        # Take off straight after the ACK: a vehicle armed on the ground disarms itself after
        # COM_DISARM_PRFLT, which at 20x is half a wall second.
        link.command(MavCmd.COMPONENT_ARM_DISARM, 1, what="arming", took_effect=lambda: self.view.armed)
        self.record.takeoff_start_us = self.view.time_us
        self.record.takeoff_wall_s = link.wall_s()
        link.command(MavCmd.NAV_TAKEOFF, what="take-off", took_effect=self._taking_off)
        self._note(f"armed, taking off to {takeoff_height_m:.2f} m")
        target_z = float(self.inputs.start_enu_m[2])
        def at_start_height() -> bool:
            self._check_crash()
            p = self.view.position
            return (
                p is not None
                and abs(p.pos_enu_m[2] - target_z) < TAKEOFF_TOLERANCE_M
                and abs(p.vel_enu_mps[2]) < SETTLED_SPEED_MPS
                and self.view.mode is FlightMode.LOITER
            )

        link.wait_until(at_start_height, 30.0, "the vehicle to reach the start height and hold")

    def _taking_off(self) -> bool:
        return self.view.mode is FlightMode.TAKEOFF or self.view.landed_state == MavLandedState.IN_AIR

    def _flight_deadline_us(self) -> int:
        return self.view.time_us + int(self.inputs.duration_us * FLIGHT_TIME_ALLOWANCE) + FLIGHT_TIME_SLACK_US

    def fly_mission(self) -> None:
        link, view = self.link, self.view
        last_seq = len(self.inputs.mission_items) - 1
        link.set_mode(FlightMode.MISSION, what="mission start")
        self.watch = watch = FailoverWatch(view, FlightMode.MISSION)
        self.record.follow_start_us = view.time_us
        self._note("mission started")
        deadline_us = self._flight_deadline_us()
        while view.mission_seq < last_seq:
            link.pump(0.02)
            self._check_crash()
            watch.check()
            self.status.show(view, self.inputs.goal_enu_m, f"item {view.mission_seq} of {last_seq + 1}")
            if view.time_us > deadline_us:
                raise FlightError(f"goal not reached: the mission was at item {view.mission_seq} of {last_seq + 1} "
                                  f"when its time ran out")
        # When the vehicle began its last item (this flight's), not when we read it: on a busy machine a backlog of
        # seconds arrives at once, and on a lossy link the messages that told of it may all have been lost for a
        # second or two, the vehicle descending all the while. The mission ends at the goal and the descent only
        # moves away from it, so the landing began where the vehicle came closest to the goal until then.
        seen_us = max(view.mission_seq_since_us, self.record.follow_start_us)
        began_us = self.record.closest_approach_us(self.inputs.goal_enu_m, self.record.follow_start_us, seen_us)
        self.record.follow_end_us = self.record.landing_start_us = began_us
        self.watch = None
        self._note("landing at the goal")

    def fly_offboard(self) -> None:
        link, view, inputs = self.link, self.view, self.inputs
        yaw_rad = 0.0
        stream = OffboardStream(inputs.trajectory, yaw_rad, link.target.sysid)
        def send_due() -> None:
            message = stream.due(link.estimated_now_us(STREAM_MAX_AHEAD_US))
            if message is not None:
                link.send(message)
        def wake_in_s() -> float:
            # On the capped clock: a silent vehicle's stream waits for its next stamp instead of spinning.
            return link.wall_s_until(stream.next_due_us(), STREAM_MAX_AHEAD_US)
        link.tickers.append(send_due)
        link.wakers.append(wake_in_s)
        try:
            primed_us = view.time_us + OFFBOARD_PRIME_US
            link.wait_until(lambda: view.time_us >= primed_us, 10.0, "the offboard stream to prime")
            link.set_mode(FlightMode.OFFBOARD, what="offboard mode")
            self.watch = watch = FailoverWatch(view, FlightMode.OFFBOARD)
            link.wait_until(lambda: view.mode is FlightMode.OFFBOARD, 5.0, "OFFBOARD in the heartbeat")
            self.before_follow()
            stream.start_us = view.time_us
            self.record.follow_start_us = stream.start_us
            self._note("offboard trajectory started")
            end_us = stream.start_us + inputs.duration_us
            try:
                while view.time_us < end_us:  # a vehicle whose clock stops is the link's to notice
                    link.pump(0.005)
                    self._check_crash()
                    watch.check()
                    self.status.show(view, inputs.goal_enu_m,
                                     f"offboard {(view.time_us - stream.start_us) * 1e-6:.1f} s")
            finally:  # a failed flight's too: a long gap in the stream is the first thing to rule out
                self._note(stream.report())
            self.record.follow_end_us = view.time_us
            self.watch = None
            link.command(MavCmd.NAV_LAND, what="landing", took_effect=lambda: view.mode is FlightMode.LAND)
            self.record.landing_start_us = view.time_us
            self._note("landing at the goal")
        finally:
            link.tickers.remove(send_due)
            link.wakers.remove(wake_in_s)

    def land_and_disarm(self) -> None:
        link, view = self.link, self.view
        def landed_and_disarmed() -> bool:
            self._check_crash()
            self.status.show(view, self.inputs.goal_enu_m, "landing")
            return view.landed_state == MavLandedState.ON_GROUND and not view.armed
        link.wait_until(landed_and_disarmed, LANDED_TIMEOUT_S, "the vehicle to land and disarm")
        self.record.landed_us = view.time_us
        self.record.landed_wall_s = link.wall_s()
        self._note("landed and disarmed")
