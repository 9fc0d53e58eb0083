"""Failsafe decisions (pure): data-link loss (NAV_DLL_ACT after COM_DL_LOSS_T without a GCS heartbeat)."""

from autopilot.params.tables.commander import DLL_ACTION_HOLD, DLL_ACTION_LAND, DLL_ACTION_RETURN
from autopilot.types import ParamReader
from sim.mavlink import FlightMode

_DLL_MODES = {DLL_ACTION_HOLD: FlightMode.LOITER, DLL_ACTION_RETURN: FlightMode.RTL, DLL_ACTION_LAND: FlightMode.LAND}


class DataLinkMonitor:
    """Counts GCS heartbeats; `check` gives the NAV_DLL_ACT mode once per loss, only in flight."""

    def __init__(self, params: ParamReader) -> None:
        self._params = params
        self._last_heartbeat_us: int | None = None
        self.lost = False

    def on_heartbeat(self, now_us: int) -> bool:
        """A GCS heartbeat; True when it ends a loss (the link is regained)."""
        self._last_heartbeat_us = now_us
        regained, self.lost = self.lost, False
        return regained

    def check(self, armed: bool, landed: bool, now_us: int) -> FlightMode | None:
        """The failsafe mode when the link has just been declared lost, else None (also for NAV_DLL_ACT 0)."""
        action = int(self._params.get("NAV_DLL_ACT"))
        last = self._last_heartbeat_us
        if action not in _DLL_MODES or last is None or self.lost or not armed or landed:
            return None
        if now_us - last < self._params.get("COM_DL_LOSS_T") * 1e6:
            return None
        self.lost = True
        return _DLL_MODES[action]
