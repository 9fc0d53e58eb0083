"""SYS_STATUS sensor bits: present, enabled and health, as MAVSDK's health checks read them (pure).

MAVSDK reports every health item true only when the gyro, accelerometer and magnetometer are
present and healthy, GPS is present and healthy, and the PREARM_CHECK health bit says arming
would be accepted (mavlink-interface section 2). GEOFENCE is not present: treehop has no fence,
and MAVProxy announces "fence present, enabled" from that bit. RC_RECEIVER stays clear because
there is no RC.
"""

from pymavlink.dialects.v20 import common as mavlink

M = mavlink
_SENSORS = (
    M.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | M.MAV_SYS_STATUS_SENSOR_3D_MAG
    | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | M.MAV_SYS_STATUS_SENSOR_GPS
    | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | M.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | M.MAV_SYS_STATUS_AHRS
    | M.MAV_SYS_STATUS_SENSOR_BATTERY
    | M.MAV_SYS_STATUS_PREARM_CHECK
)


def sensor_bits(prearm_ok: bool, battery_ok: bool) -> tuple[int, int, int]:
    """(present, enabled, health) for SYS_STATUS's onboard_control_sensors_* fields."""
    health = _SENSORS
    if not prearm_ok:
        health &= ~M.MAV_SYS_STATUS_PREARM_CHECK
    if not battery_ok:
        health &= ~M.MAV_SYS_STATUS_SENSOR_BATTERY
    return _SENSORS, _SENSORS, health
