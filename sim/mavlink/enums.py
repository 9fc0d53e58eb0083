"""MAVLink enum values both sides use, by name (the common dialect's numbers, checked against it in tests)."""

import enum


class MavResult(enum.IntEnum):
    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5
    COMMAND_LONG_ONLY = 7
    COMMAND_INT_ONLY = 8
    COMMAND_UNSUPPORTED_MAV_FRAME = 9  # newer than pymavlink 2.4.50's enum


class MavMissionResult(enum.IntEnum):
    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


class MavMissionType(enum.IntEnum):
    MISSION = 0
    FENCE = 1
    RALLY = 2
    ALL = 255


class MavFrame(enum.IntEnum):
    GLOBAL = 0
    LOCAL_NED = 1
    MISSION = 2
    GLOBAL_RELATIVE_ALT = 3
    LOCAL_ENU = 4
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6
    LOCAL_OFFSET_NED = 7
    BODY_NED = 8
    BODY_OFFSET_NED = 9
    GLOBAL_TERRAIN_ALT = 10
    GLOBAL_TERRAIN_ALT_INT = 11


AMSL_FRAMES = frozenset({MavFrame.GLOBAL, MavFrame.GLOBAL_INT})
RELATIVE_ALT_FRAMES = frozenset({MavFrame.GLOBAL_RELATIVE_ALT, MavFrame.GLOBAL_RELATIVE_ALT_INT})
TERRAIN_ALT_FRAMES = frozenset({MavFrame.GLOBAL_TERRAIN_ALT, MavFrame.GLOBAL_TERRAIN_ALT_INT})


class MavCmd(enum.IntEnum):
    """The MAV_CMD values treehop sends, flies or answers."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    NAV_DELAY = 93
    DO_ORBIT = 34
    DO_SET_MODE = 176
    DO_CHANGE_SPEED = 178
    DO_SET_HOME = 179
    DO_REPOSITION = 192
    DO_FLIGHTTERMINATION = 185
    MISSION_START = 300
    DO_SET_MISSION_CURRENT = 224
    COMPONENT_ARM_DISARM = 400
    INJECT_FAILURE = 420
    GET_HOME_POSITION = 410
    GET_MESSAGE_INTERVAL = 510
    SET_MESSAGE_INTERVAL = 511
    REQUEST_MESSAGE = 512
    REQUEST_PROTOCOL_VERSION = 519
    REQUEST_AUTOPILOT_CAPABILITIES = 520
    NAV_FENCE_RETURN_POINT = 5000
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
    NAV_FENCE_CIRCLE_INCLUSION = 5003
    NAV_FENCE_CIRCLE_EXCLUSION = 5004
    NAV_RALLY_POINT = 5100


FENCE_RALLY_COMMANDS = frozenset({
    MavCmd.NAV_FENCE_RETURN_POINT, MavCmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, MavCmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    MavCmd.NAV_FENCE_CIRCLE_INCLUSION, MavCmd.NAV_FENCE_CIRCLE_EXCLUSION, MavCmd.NAV_RALLY_POINT,
})


class MavSeverity(enum.IntEnum):
    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6
    DEBUG = 7


class MavType(enum.IntEnum):
    GENERIC = 0
    QUADROTOR = 2
    GCS = 6


class MavAutopilot(enum.IntEnum):
    GENERIC = 0
    INVALID = 8
    PX4 = 12


class MavState(enum.IntEnum):
    UNINIT = 0
    BOOT = 1
    CALIBRATING = 2
    STANDBY = 3
    ACTIVE = 4
    CRITICAL = 5
    EMERGENCY = 6
    POWEROFF = 7
    FLIGHT_TERMINATION = 8


class MavModeFlag(enum.IntFlag):
    CUSTOM_MODE_ENABLED = 1
    TEST_ENABLED = 2
    AUTO_ENABLED = 4
    GUIDED_ENABLED = 8
    STABILIZE_ENABLED = 16
    HIL_ENABLED = 32
    MANUAL_INPUT_ENABLED = 64
    SAFETY_ARMED = 128


class MavLandedState(enum.IntEnum):
    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


class MavVtolState(enum.IntEnum):
    UNDEFINED = 0


class MavParamType(enum.IntEnum):
    UINT8 = 1
    INT8 = 2
    UINT16 = 3
    INT16 = 4
    UINT32 = 5
    INT32 = 6
    UINT64 = 7
    INT64 = 8
    REAL32 = 9
    REAL64 = 10


class MissionState(enum.IntEnum):
    """MISSION_CURRENT.mission_state."""

    UNKNOWN = 0
    NO_MISSION = 1
    NOT_STARTED = 2
    ACTIVE = 3
    PAUSED = 4
    COMPLETE = 5


class MavSysStatusSensor(enum.IntFlag):
    SENSOR_3D_GYRO = 1
    SENSOR_3D_ACCEL = 2
    SENSOR_3D_MAG = 4
    SENSOR_ABSOLUTE_PRESSURE = 8
    SENSOR_GPS = 32
    SENSOR_ANGULAR_RATE_CONTROL = 1024
    SENSOR_ATTITUDE_STABILIZATION = 2048
    SENSOR_YAW_POSITION = 4096
    SENSOR_Z_ALTITUDE_CONTROL = 8192
    SENSOR_XY_POSITION_CONTROL = 16384
    SENSOR_MOTOR_OUTPUTS = 32768
    GEOFENCE = 1048576
    AHRS = 2097152
    SENSOR_BATTERY = 33554432
    PREARM_CHECK = 268435456


class MavProtocolCapability(enum.IntFlag):
    MISSION_FLOAT = 1
    PARAM_FLOAT = 2
    MISSION_INT = 4
    COMMAND_INT = 8
    PARAM_ENCODE_BYTEWISE = 16
    SET_POSITION_TARGET_LOCAL_NED = 128
    FLIGHT_TERMINATION = 2048
    MAVLINK2 = 8192
    MISSION_FENCE = 16384
    MISSION_RALLY = 32768


class MavBatteryFunction(enum.IntEnum):
    ALL = 1


class MavBatteryChargeState(enum.IntEnum):
    """BATTERY_STATUS.charge_state: PX4's battery warning levels (BAT_LOW_THR, BAT_CRIT_THR, BAT_EMERGEN_THR)."""

    UNDEFINED = 0
    OK = 1
    LOW = 2
    CRITICAL = 3
    EMERGENCY = 4
    FAILED = 5


class MavBatteryType(enum.IntEnum):
    LIPO = 1


class FailureUnit(enum.IntEnum):
    """MAV_CMD_INJECT_FAILURE param1: the part that fails."""

    SENSOR_GYRO = 0
    SENSOR_ACCEL = 1
    SENSOR_MAG = 2
    SENSOR_BARO = 3
    SENSOR_GPS = 4
    SENSOR_OPTICAL_FLOW = 5
    SENSOR_VIO = 6
    SENSOR_DISTANCE_SENSOR = 7
    SENSOR_AIRSPEED = 8
    SYSTEM_BATTERY = 100
    SYSTEM_MOTOR = 101
    SYSTEM_SERVO = 102
    SYSTEM_AVOIDANCE = 103
    SYSTEM_RC_SIGNAL = 104
    SYSTEM_MAVLINK_SIGNAL = 105


class FailureType(enum.IntEnum):
    """MAV_CMD_INJECT_FAILURE param2: how it fails (OK clears an injected failure)."""

    OK = 0
    OFF = 1
    STUCK = 2
    GARBAGE = 3
    WRONG = 4
    SLOW = 5
    DELAYED = 6
    INTERMITTENT = 7


class MavComponent(enum.IntEnum):
    """Component ids: the autopilot's, and QGC's and MAVSDK's mission planner."""

    AUTOPILOT1 = 1
    MISSIONPLANNER = 190


class GpsFixType(enum.IntEnum):
    NO_FIX = 1
    FIX_3D = 3


class PositionTargetTypemask(enum.IntFlag):
    """SET_POSITION_TARGET_*.type_mask: the bits say which fields to ignore."""

    X_IGNORE = 1
    Y_IGNORE = 2
    Z_IGNORE = 4
    VX_IGNORE = 8
    VY_IGNORE = 16
    VZ_IGNORE = 32
    AX_IGNORE = 64
    AY_IGNORE = 128
    AZ_IGNORE = 256
    FORCE_SET = 512
    YAW_IGNORE = 1024
    YAW_RATE_IGNORE = 2048


class MavParamError(enum.IntEnum):
    """PARAM_ERROR.error."""

    NO_ERROR = 0
    DOES_NOT_EXIST = 1
    VALUE_OUT_OF_RANGE = 2
    PERMISSION_DENIED = 3
    COMPONENT_NOT_FOUND = 4
    READ_ONLY = 5


class MissionMode(enum.IntEnum):
    """MISSION_CURRENT.mission_mode."""

    UNKNOWN = 0
    IN_MISSION = 1
    SUSPENDED = 2


class FtpOpcode(enum.IntEnum):
    """MAVLink FTP (FILE_TRANSFER_PROTOCOL payload) opcodes treehop answers."""

    OPEN_FILE_RO = 4
    NAK = 129


class FtpError(enum.IntEnum):
    UNKNOWN_COMMAND = 7
    FILE_NOT_FOUND = 10
