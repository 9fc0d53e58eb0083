"""The commander: arming (arm, disarm, pre-arm checks, auto-disarm), the mode state machine, the failsafes."""

from .commander import Commander

__all__ = ["Commander"]
