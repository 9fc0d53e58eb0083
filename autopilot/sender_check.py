"""Which sender may change the vehicle, without signing (pure): ArduPilot's SYSID_ENFORCE with PX4's names.

With MAV_GCS_SYSID 0 (the default, as PX4) anyone may. Otherwise commands, SET_MODE, parameter
writes, offboard setpoints and mission messages from any other system id are refused (the mission
protocol answers MAV_MISSION_DENIED, the rest is dropped without a reply, so a spoofer learns
nothing), and only that system's GCS heartbeats feed the data-link loss timer. While a signing key
is set, only heartbeats signed with it do: PX4 accepts heartbeats unsigned, which lets anyone who
can send one keep the GCS-loss failsafe from firing.
"""

from collections.abc import Callable

from autopilot.params.tables.security import ANY_GCS
from autopilot.types import ParamReader
from sim.mavlink import MAVLinkMessage, MavType, mavlink

CONTROL_MESSAGES = frozenset((
    mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT, mavlink.MAVLINK_MSG_ID_SET_MODE,
    mavlink.MAVLINK_MSG_ID_PARAM_SET, mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED,
    mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT,
))
"""What only the vehicle's ground station may send (the mission messages are refused with an ACK)."""


class SenderCheck:
    """`controls(msg)`: may its sender change the vehicle; `feeds_link_timer(msg)`: does this heartbeat count."""

    def __init__(self, params: ParamReader, signing_active: Callable[[], bool] = lambda: False) -> None:
        self._params = params
        self.signing_active = signing_active
        self.refused = 0
        self.heartbeats_ignored = 0
        """GCS heartbeats that did not feed the data-link timer: another system's, or unsigned while a key is set."""

    def is_gcs(self, msg: MAVLinkMessage) -> bool:
        gcs = int(self._params.get("MAV_GCS_SYSID"))
        return gcs == ANY_GCS or msg.get_srcSystem() == gcs

    def controls(self, msg: MAVLinkMessage) -> bool:
        """False (and counted) for a message from a system that is not the vehicle's GCS."""
        if self.is_gcs(msg):
            return True
        self.refused += 1
        return False

    def feeds_link_timer(self, msg: MAVLinkMessage) -> bool:
        if msg.type != MavType.GCS:
            return False
        if self.is_gcs(msg) and (msg.get_signed() or not self.signing_active()):
            return True
        self.heartbeats_ignored += 1
        return False

    def summary(self) -> str:
        return f"{self.refused} refused from other systems, {self.heartbeats_ignored} GCS heartbeats ignored"
