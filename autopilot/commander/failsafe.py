"""The data link to the ground station (pure): lost after COM_DL_LOSS_T without its heartbeat.

Only the vehicle's GCS feeds the timer: the system MAV_GCS_SYSID names (the sender check drops the
others before they get here) or, with MAV_GCS_SYSID 0, the first GCS heard, so a second system
sending GCS heartbeats (a spoofer, a stray script) cannot keep the link-loss failsafe from firing.
The loss is a condition (the failsafe arbiter acts on its start and announces its end).
"""

from autopilot.types import ParamReader


class DataLinkMonitor:
    """`on_heartbeat` for each GCS heartbeat; `lost(now_us)`: the link is lost now."""

    def __init__(self, params: ParamReader) -> None:
        self._params = params
        self._last_heartbeat_us: int | None = None
        self._gcs_sysid: int | None = None

    def on_heartbeat(self, sysid: int, now_us: int) -> None:
        if self._gcs_sysid is None:
            self._gcs_sysid = sysid
        if sysid == self._gcs_sysid:
            self._last_heartbeat_us = now_us

    def connected(self, now_us: int) -> bool:
        """A GCS has been heard within COM_DL_LOSS_T."""
        return self._last_heartbeat_us is not None and not self.lost(now_us)

    def lost(self, now_us: int) -> bool:
        """False before the first heartbeat (there is no link to lose yet), as PX4."""
        last = self._last_heartbeat_us
        return last is not None and now_us - last >= self._params.get("COM_DL_LOSS_T") * 1e6
