"""The MAVLink vocabulary both sides share: enum values by name, PX4's custom modes, the one mission
item type with its wire encoding, PX4's port scheme, and the common dialect's messages.

This is the only part of sim that imports pymavlink.
"""

from .dialect import MAVLinkMessage, mavlink
from .enums import (
    AMSL_FRAMES,
    FENCE_RALLY_COMMANDS,
    RELATIVE_ALT_FRAMES,
    TERRAIN_ALT_FRAMES,
    FailureType,
    FailureUnit,
    FtpError,
    FtpOpcode,
    GpsFixType,
    MavAutopilot,
    MavBatteryChargeState,
    MavBatteryFunction,
    MavBatteryType,
    MavCmd,
    MavComponent,
    MavFrame,
    MavLandedState,
    MavMissionResult,
    MavMissionType,
    MavModeFlag,
    MavParamError,
    MavParamType,
    MavProtocolCapability,
    MavResult,
    MavSeverity,
    MavState,
    MavSysStatusSensor,
    MavType,
    MavVtolState,
    MissionMode,
    MissionState,
    PositionTargetTypemask,
)
from .mission_item import DEG_E7, GLOBAL_FRAMES, LOCAL_E4, MissionItem
from .ports import INSTANCE_MAX, Px4Ports, px4_ports
from .px4_mode import FlightMode, Px4AutoSubMode, Px4MainMode, Px4PosctlSubMode, decode_custom_mode, encode_custom_mode

__all__ = [
    "AMSL_FRAMES", "DEG_E7", "FENCE_RALLY_COMMANDS", "GLOBAL_FRAMES", "LOCAL_E4", "RELATIVE_ALT_FRAMES",
    "TERRAIN_ALT_FRAMES", "FailureType", "FailureUnit",
    "FlightMode", "FtpError", "FtpOpcode", "GpsFixType", "MAVLinkMessage", "MavAutopilot",
    "MavBatteryChargeState", "MavBatteryFunction", "MavBatteryType", "MavCmd", "MavComponent", "MavFrame",
    "MavLandedState",
    "MavMissionResult", "MavMissionType", "MavModeFlag", "MavParamError", "MavParamType",
    "MavProtocolCapability", "MavResult", "MavSeverity", "MavState", "MavSysStatusSensor", "MavType",
    "MavVtolState", "MissionItem", "MissionMode", "MissionState", "PositionTargetTypemask", "Px4AutoSubMode",
    "INSTANCE_MAX", "Px4MainMode", "Px4Ports", "Px4PosctlSubMode", "decode_custom_mode", "encode_custom_mode",
    "mavlink", "px4_ports",
]
