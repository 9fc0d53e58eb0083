"""PX4's flight modes and their custom-mode encoding (px4_custom_mode.h): main mode, sub mode."""

import enum

MAIN_MODE_SHIFT, SUB_MODE_SHIFT = 16, 24
_BYTE = 0xFF


class Px4MainMode(enum.IntEnum):
    MANUAL = 1
    ALTCTL = 2
    POSCTL = 3
    AUTO = 4
    ACRO = 5
    OFFBOARD = 6
    STABILIZED = 7


class Px4PosctlSubMode(enum.IntEnum):
    POSCTL = 0
    ORBIT = 1


class Px4AutoSubMode(enum.IntEnum):
    READY = 1
    TAKEOFF = 2
    LOITER = 3
    MISSION = 4
    RTL = 5
    LAND = 6


def encode_custom_mode(main: int, sub: int = 0) -> int:
    """HEARTBEAT.custom_mode: main mode in bits 16-23, sub mode in bits 24-31."""
    return (main << MAIN_MODE_SHIFT) | (sub << SUB_MODE_SHIFT)


def decode_custom_mode(custom_mode: int) -> tuple[int, int]:
    """(main mode, sub mode) of a HEARTBEAT or SET_MODE custom_mode."""
    return (custom_mode >> MAIN_MODE_SHIFT) & _BYTE, (custom_mode >> SUB_MODE_SHIFT) & _BYTE


class FlightMode(enum.Enum):
    """PX4 flight modes as (main mode, sub mode) of px4_custom_mode."""

    MANUAL = (Px4MainMode.MANUAL, 0)
    ALTCTL = (Px4MainMode.ALTCTL, 0)
    POSCTL = (Px4MainMode.POSCTL, Px4PosctlSubMode.POSCTL)
    ORBIT = (Px4MainMode.POSCTL, Px4PosctlSubMode.ORBIT)
    """PX4's NAVIGATION_STATE_ORBIT, which its commander reports as POSCTL's ORBIT sub mode."""
    READY = (Px4MainMode.AUTO, Px4AutoSubMode.READY)
    TAKEOFF = (Px4MainMode.AUTO, Px4AutoSubMode.TAKEOFF)
    LOITER = (Px4MainMode.AUTO, Px4AutoSubMode.LOITER)
    MISSION = (Px4MainMode.AUTO, Px4AutoSubMode.MISSION)
    RTL = (Px4MainMode.AUTO, Px4AutoSubMode.RTL)
    LAND = (Px4MainMode.AUTO, Px4AutoSubMode.LAND)
    ACRO = (Px4MainMode.ACRO, 0)
    OFFBOARD = (Px4MainMode.OFFBOARD, 0)
    STABILIZED = (Px4MainMode.STABILIZED, 0)

    @property
    def custom_mode(self) -> int:
        return encode_custom_mode(*self.value)

    @property
    def is_auto(self) -> bool:
        """AUTO and OFFBOARD: what HEARTBEAT's base mode reports as MAV_MODE_FLAG_AUTO_ENABLED."""
        return self.value[0] in (Px4MainMode.AUTO, Px4MainMode.OFFBOARD)

    @classmethod
    def from_px4(cls, main: int, sub: int) -> "FlightMode | None":
        """The mode for a main/sub pair; POSCTL's other sub modes count as POSCTL, AUTO needs a sub mode."""
        if main == Px4MainMode.POSCTL:
            return cls.ORBIT if sub == Px4PosctlSubMode.ORBIT else cls.POSCTL
        key = (main, sub if main == Px4MainMode.AUTO else 0)
        return next((mode for mode in cls if mode.value == key), None)

    @classmethod
    def from_custom_mode(cls, custom_mode: int) -> "FlightMode | None":
        return cls.from_px4(*decode_custom_mode(custom_mode))
