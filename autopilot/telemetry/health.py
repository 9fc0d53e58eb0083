"""SYS_STATUS sensor bits: present, enabled and health, as MAVSDK's health checks read them (pure).

MAVSDK reports every health item true only when the gyro, accelerometer and magnetometer are
present and healthy, GPS is present and healthy, and the PREARM_CHECK health bit says arming
would be accepted (mavlink-interface section 2). GPS is healthy with a recent 3D fix; AHRS and
the position-control bits with the estimator's absolute position valid (PX4 clears them as
its EKF2 loses the position). GEOFENCE is present, enabled and healthy as navigator/geofence.py's
`status` says (MAVProxy announces "fence present, enabled" and a breach from it). RC_RECEIVER
stays clear because there is no RC. PREARM_CHECK includes the health pre-arm checks. A sensor with an
injected failure (gyro, accelerometer, barometer, GPS) loses its health bit, as PX4 clears it when the
sensor times out or freezes.
"""

from autopilot.failure.injection import SENSOR_UNITS
from autopilot.navigator.geofence import GeofenceStatus
from sim.mavlink import FailureUnit, MavSysStatusSensor

_SENSORS = (
    MavSysStatusSensor.SENSOR_3D_GYRO
    | MavSysStatusSensor.SENSOR_3D_ACCEL
    | MavSysStatusSensor.SENSOR_3D_MAG
    | MavSysStatusSensor.SENSOR_ABSOLUTE_PRESSURE
    | MavSysStatusSensor.SENSOR_GPS
    | MavSysStatusSensor.SENSOR_ANGULAR_RATE_CONTROL
    | MavSysStatusSensor.SENSOR_ATTITUDE_STABILIZATION
    | MavSysStatusSensor.SENSOR_YAW_POSITION
    | MavSysStatusSensor.SENSOR_Z_ALTITUDE_CONTROL
    | MavSysStatusSensor.SENSOR_XY_POSITION_CONTROL
    | MavSysStatusSensor.SENSOR_MOTOR_OUTPUTS
    | MavSysStatusSensor.AHRS
    | MavSysStatusSensor.SENSOR_BATTERY
    | MavSysStatusSensor.PREARM_CHECK
)


_POSITION = MavSysStatusSensor.AHRS | MavSysStatusSensor.SENSOR_XY_POSITION_CONTROL
_FAILED_BITS = {
    SENSOR_UNITS[FailureUnit.SENSOR_GYRO][1]: MavSysStatusSensor.SENSOR_3D_GYRO,
    SENSOR_UNITS[FailureUnit.SENSOR_ACCEL][1]: MavSysStatusSensor.SENSOR_3D_ACCEL,
    SENSOR_UNITS[FailureUnit.SENSOR_BARO][1]: MavSysStatusSensor.SENSOR_ABSOLUTE_PRESSURE,
    SENSOR_UNITS[FailureUnit.SENSOR_GPS][1]: MavSysStatusSensor.SENSOR_GPS,
}


def sensor_bits(prearm_ok: bool, battery_ok: bool, gps_ok: bool = True,
                position_ok: bool = True, failed_sensors: tuple[str, ...] = (),
                fence: GeofenceStatus | None = None) -> tuple[int, int, int]:
    """(present, enabled, health) for SYS_STATUS's onboard_control_sensors_* fields (`fence` None: no geofence)."""
    present = enabled = health = _SENSORS
    if fence is not None and fence.present:
        present |= MavSysStatusSensor.GEOFENCE
        if fence.enabled:
            enabled |= MavSysStatusSensor.GEOFENCE
        if fence.healthy:
            health |= MavSysStatusSensor.GEOFENCE
    for name in failed_sensors:
        health &= ~_FAILED_BITS[name]
    if not gps_ok:
        health &= ~MavSysStatusSensor.SENSOR_GPS
    if not position_ok:
        health &= ~_POSITION
    if not prearm_ok:
        health &= ~MavSysStatusSensor.PREARM_CHECK
    if not battery_ok:
        health &= ~MavSysStatusSensor.SENSOR_BATTERY
    return present, enabled, health
