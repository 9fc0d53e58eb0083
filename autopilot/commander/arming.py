"""Arming: the arm state, the pre-arm checks and auto-disarm (PX4's arm state machine and AutoDisarm, pure)."""

from autopilot.types import ACCEPT, Decision, ParamReader
from sim.mavlink import FlightMode, MavResult

from .prearm_checks import PREFLIGHT_FAIL

ARMABLE_MODES = (FlightMode.LOITER, FlightMode.POSCTL, FlightMode.TAKEOFF, FlightMode.MISSION, FlightMode.OFFBOARD)


class Arming:
    """Armed or not; `crashed` latches the first crash (arming is refused from then on)."""

    def __init__(self, params: ParamReader, boot_us: int) -> None:
        self._params = params
        self.armed = False
        self.crashed = False
        self.terminated = False
        """Latched by a flight termination: arming is refused until the autopilot restarts, as PX4."""
        self._landed_since_us: int | None = boot_us
        self._flew_since_arming = False

    def prearm_failure(self, landed: bool, mode: FlightMode, mode_refusal: str | None) -> str | None:
        """Why arming would be refused now, or None; `mode_refusal` is the mode's own (a source not ready)."""
        if self.crashed:
            return "vehicle crashed: restart the autopilot"
        if self.terminated:
            return "flight terminated: restart the autopilot"
        if not landed:
            return "vehicle is not landed"
        if mode not in ARMABLE_MODES:
            return f"arming is not possible in {mode.name}: switch to LOITER first"
        return mode_refusal

    def arm(self, failure: str | None, landed: bool, now_us: int) -> Decision:
        """Arm unless `failure` (the pre-arm failure, None when forced or fine) says why not."""
        if self.armed:
            return ACCEPT
        if failure is not None:
            text = failure if failure.startswith(PREFLIGHT_FAIL) else f"Arming denied: {failure}"
            return Decision(MavResult.TEMPORARILY_REJECTED, text)
        self.armed = True
        self._flew_since_arming = False
        self._landed_since_us = now_us if landed else None
        return ACCEPT

    def disarm(self, landed: bool, force: bool) -> Decision:
        if self.armed and not landed and not force:
            return Decision(MavResult.TEMPORARILY_REJECTED, "Disarming denied: not landed (force to kill)")
        self.armed = False
        return ACCEPT

    def auto_disarm_due(self, landed: bool, mode: FlightMode, now_us: int) -> str | None:
        """Why to disarm now: COM_DISARM_PRFLT after arming without takeoff, COM_DISARM_LAND after landing."""
        if not landed:
            self._landed_since_us = None
            self._flew_since_arming = self._flew_since_arming or self.armed
            return None
        if self._landed_since_us is None:
            self._landed_since_us = now_us
        if not self.armed or mode is FlightMode.TAKEOFF:
            return None
        limit_s = self._params.get("COM_DISARM_LAND" if self._flew_since_arming else "COM_DISARM_PRFLT")
        if limit_s > 0.0 and now_us - self._landed_since_us >= limit_s * 1e6:
            return "automatically (landed)" if self._flew_since_arming else "automatically (no takeoff)"
        return None
