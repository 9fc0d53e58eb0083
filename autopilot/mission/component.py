"""MissionService: the store, protocol server, executive and reporter as one vehicle component.

It is what `Vehicle.attach_mission` takes: MISSION_* messages (`on_message`), the mission
commands (`on_command`), retransmissions and progress broadcasts (`tick`), MISSION_CURRENT for
the telemetry stream (`mission_current`), and the AUTO.MISSION setpoint source
(`engage_refusal`, `setpoint`). The vehicle is in AUTO.MISSION while the commander keeps asking
for setpoints, which is how the reports tell an active mission from a paused one.
"""

from autopilot.commands import Command
from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.navigator.mission import MissionExecutive
from autopilot.types import Decision, ParamReader, Vec3
from sim.mavlink import MavCmd, MavResult, MissionItem, mavlink
from sim.quadrotor import QuadState

from .fence import FenceStore
from .geometry import MissionFrames
from .protocol import MissionServer
from .reports import MissionReporter
from .store import MissionStore
from .validation import POSITION_COMMANDS, ItemValidator


class MissionService:
    def __init__(self, frames: MissionFrames, params: ParamReader, sysid: int, compid: int = 1,
                 fence: FenceStore | None = None) -> None:
        """`fence`: where accepted fence uploads go (the vehicle's geofence reads it); None: a store of its own."""
        self.store = MissionStore()
        self._frames = frames
        self.server = MissionServer(self.store, ItemValidator(frames), sysid, compid, fence=fence)
        self.executive = MissionExecutive(self.store, frames, params)
        self.reporter = MissionReporter(self.store, self.executive)

    def on_message(self, msg: mavlink.MAVLink_message, now_us: int) -> list[mavlink.MAVLink_message]:
        return self.server.on_message(msg, now_us)

    def on_command(self, cmd: Command, now_us: int) -> Decision:
        """MAV_CMD_MISSION_START (p1 >= 0 starts at that item) and MAV_CMD_DO_SET_MISSION_CURRENT."""
        if cmd.command == MavCmd.MISSION_START:
            if self.store.count == 0:
                return Decision(MavResult.DENIED, "Mission start denied: no mission uploaded")
            first = cmd.param(1, -1.0)
            if first >= 0 and not self.store.set_current(int(first)):
                return Decision(
                    MavResult.DENIED, f"Mission start denied: item {first:g} does not exist ({self.store.count} items)"
                )
            return Decision(MavResult.ACCEPTED)
        result = self.server.set_current_command(cmd.param(1, -1.0))
        reason = (
            None
            if result == MavResult.ACCEPTED
            else f"Set mission current denied: item {cmd.param(1, -1.0):g} does not exist"
        )
        return Decision(result, reason)

    def tick(self, now_us: int) -> list[mavlink.MAVLink_message]:
        return self.server.tick(now_us) + self.reporter.tick(now_us, self.executive.engaged(now_us))

    def mission_current(self, now_us: int) -> mavlink.MAVLink_message:
        return self.reporter.current(self.executive.engaged(now_us))

    def positions(self, items: tuple[MissionItem, ...] | None = None) -> list[tuple[int, Vec3]]:
        """(seq, NED m) of every item with a horizontal position, of `items` (None: the stored mission), for the
        geofence checks at upload and before arming."""
        return [(item.seq, self._frames.position_ned_m(item.frame, item.x, item.y, item.z))
                for item in (self.store.mission.items if items is None else items)
                if item.command in POSITION_COMMANDS and (item.x, item.y) != (0, 0)]

    def takes_off(self) -> bool:
        """The mission flies its own take-off: the first position item from the current one is NAV_TAKEOFF."""
        items = self.store.mission.items[self.store.current_seq:]
        first = next((item for item in items if item.command in POSITION_COMMANDS), None)
        return first is not None and first.command == MavCmd.NAV_TAKEOFF

    def engage_refusal(self, now_us: int) -> str | None:
        return self.executive.engage_refusal(now_us)

    def setpoint(self, state: QuadState, now_us: int, landed: bool) -> TrajectorySetpoint | None:
        return self.executive.setpoint(state, now_us, landed)

    def take_rtl_request(self) -> bool:
        """True once when the mission reached a NAV_RETURN_TO_LAUNCH: the vehicle switches to AUTO.RTL."""
        wanted, self.executive.wants_rtl = self.executive.wants_rtl, False
        return wanted
