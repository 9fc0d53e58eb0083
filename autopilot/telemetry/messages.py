"""MAVLink message builders: one vehicle snapshot in, one message out, with PX4's field conventions (pure).

Positions in LOCAL_POSITION_NED are NED metres from the map origin; global positions come from
the tangent-plane projection whose reference is the map origin's geodetic position. Integer
fields follow the spec's units: degE7, mm, cm/s, cdeg, mV, cA.
"""

import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass

from autopilot.estimator import EstimatorFlags, EstimatorStatus
from autopilot.navigator.geofence import GeofenceStatus
from autopilot.telemetry.battery import BatteryState
from autopilot.telemetry.health import sensor_bits
from autopilot.types import Home, OrbitStatus
from sim.frames import quat_rotate_inverse, quat_to_euler, quat_yaw
from sim.geodesy import LocalProjection
from sim.mavlink import (
    FlightMode,
    GpsFixType,
    MavAutopilot,
    MavBatteryChargeState,
    MavBatteryFunction,
    MavBatteryType,
    MavFrame,
    MavLandedState,
    MavModeFlag,
    MavProtocolCapability,
    MavState,
    MavType,
    MavVtolState,
    MissionState,
    mavlink,
)
from sim.quadrotor import QuadState
from sim.sensors import GpsSample

GRAVITY_MPS2 = 9.80665
UINT16_MAX = 65535
INT16_MAX = 32767
# Earth's field near PX4's default home (Zurich), NED gauss; rotated into the body for HIGHRES_IMU.
_MAG_NED_GAUSS = (0.21, 0.01, 0.43)
_SEA_LEVEL_HPA = 1013.25
_STATUSTEXT_CHUNK = 50
_AUTO_FLAGS = MavModeFlag.AUTO_ENABLED | MavModeFlag.GUIDED_ENABLED | MavModeFlag.STABILIZE_ENABLED
# PX4 SITL's simulated receiver reports these dilutions of precision (SensorGpsSim); GPS_RAW_INT
# carries them in eph/epv, and the receiver's own accuracies (the noise figures) in h_acc/v_acc.
_GPS_HDOP, _GPS_VDOP = 0.7, 1.1
_GPS_STALE_US = 1_000_000
_BATTERY_CELL_FIELDS = 10
_POSITION_FLAGS = EstimatorFlags.POS_HORIZ_ABS | EstimatorFlags.POS_VERT_ABS

CAPABILITIES = (
    MavProtocolCapability.MISSION_FLOAT
    | MavProtocolCapability.MISSION_INT
    | MavProtocolCapability.PARAM_FLOAT
    | MavProtocolCapability.COMMAND_INT
    | MavProtocolCapability.PARAM_ENCODE_BYTEWISE
    | MavProtocolCapability.SET_POSITION_TARGET_LOCAL_NED
    | MavProtocolCapability.FLIGHT_TERMINATION
    | MavProtocolCapability.MAVLINK2
    | MavProtocolCapability.MISSION_FENCE
    | MavProtocolCapability.MISSION_RALLY
)
# Reported as PX4 v1.15.0 release ((major << 24) | (minor << 16) | (patch << 8) | 255 = official).
FLIGHT_SW_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255
_UID_BASE = 0x7EE0_0000


@dataclass(frozen=True, slots=True)
class VehicleSnapshot:
    """Everything telemetry reports, taken once per step in which some stream is due."""

    time_us: int
    system_id: int
    state: QuadState
    armed: bool
    mode: FlightMode
    landed: bool
    failsafe: bool
    crashed: bool
    prearm_ok: bool
    home: Home
    origin: LocalProjection
    battery: BatteryState
    failed_sensors: tuple[str, ...] = ()
    """Sensors with an injected failure, as HealthInputs names them: SYS_STATUS clears their health bits."""
    comm_errors: int = 0
    """Bad datagrams received on all links, reported as SYS_STATUS.errors_comm."""
    estimator: EstimatorStatus | None = None
    """The estimator's health (ESTIMATOR_STATUS, SYS_STATUS's AHRS and position bits); None: not running."""
    gps: GpsSample | None = None
    """The latest GPS sample received (GPS_RAW_INT), None before the first."""
    orbit: OrbitStatus | None = None
    """The orbit being flown, if any."""
    epoch_unix_us: int = 0
    """Unix time at simulated time 0 (0: unknown); the vehicle's wall clock runs on simulated time, as in lockstep."""
    fence: GeofenceStatus | None = None
    """SYS_STATUS's geofence bits; None: the vehicle has no geofence."""


def _gps_ok(s: VehicleSnapshot) -> bool:
    g = s.gps
    return g is not None and g.fix_type >= GpsFixType.FIX_3D and s.time_us - g.time_us <= _GPS_STALE_US


def _position_ok(s: VehicleSnapshot) -> bool:
    return s.estimator is not None and _POSITION_FLAGS in s.estimator.flags


def _percent(fraction: float) -> int:
    return int(round(fraction * 100))


def _time_ms(s: VehicleSnapshot) -> int:
    return s.time_us // 1000


def _deg_e7(deg: float) -> int:
    return int(round(deg * 1e7))


def heartbeat(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    base = MavModeFlag.CUSTOM_MODE_ENABLED
    if s.armed:
        base |= MavModeFlag.SAFETY_ARMED
    if s.mode.is_auto:
        base |= _AUTO_FLAGS
    elif s.mode in (FlightMode.POSCTL, FlightMode.ORBIT):
        base |= MavModeFlag.STABILIZE_ENABLED | MavModeFlag.GUIDED_ENABLED
    if s.crashed:
        status = MavState.EMERGENCY
    elif s.armed:
        status = MavState.CRITICAL if s.failsafe else MavState.ACTIVE
    else:
        status = MavState.STANDBY
    return mavlink.MAVLink_heartbeat_message(MavType.QUADROTOR, MavAutopilot.PX4, base, s.mode.custom_mode, status, 3)


def sys_status(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    b = s.battery
    present, enabled, health = sensor_bits(s.prearm_ok, b.warning == MavBatteryChargeState.OK, _gps_ok(s),
                                           _position_ok(s), s.failed_sensors, s.fence)
    return mavlink.MAVLink_sys_status_message(
        present, enabled, health, 0, int(b.voltage_v * 1000), int(b.current_a * 100),
        _percent(b.remaining_frac), 0, min(s.comm_errors, UINT16_MAX), 0, 0, 0, 0,
    )


def attitude(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    roll, pitch, yaw = quat_to_euler(s.state.q_wxyz)
    p, q, r = s.state.rate_frd_radps
    return mavlink.MAVLink_attitude_message(_time_ms(s), roll, pitch, yaw, p, q, r)


def attitude_quaternion(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    w, x, y, z = s.state.q_wxyz
    p, q, r = s.state.rate_frd_radps
    return mavlink.MAVLink_attitude_quaternion_message(_time_ms(s), w, x, y, z, p, q, r)


def local_position_ned(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    (n, e, d), (vn, ve, vd) = s.state.pos_ned_m, s.state.vel_ned_mps
    return mavlink.MAVLink_local_position_ned_message(_time_ms(s), n, e, d, vn, ve, vd)


def _heading_cdeg(s: VehicleSnapshot) -> int:
    return int(round(math.degrees(quat_yaw(s.state.q_wxyz)) % 360.0 * 100)) % 36000


def global_position_int(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    lat, lon, alt = s.origin.to_global(*s.state.pos_ned_m)
    rel_alt_m = s.home.pos_ned_m[2] - s.state.pos_ned_m[2]
    vn, ve, vd = s.state.vel_ned_mps
    return mavlink.MAVLink_global_position_int_message(
        _time_ms(s), _deg_e7(lat), _deg_e7(lon), int(alt * 1000), int(rel_alt_m * 1000),
        int(vn * 100), int(ve * 100), int(vd * 100), _heading_cdeg(s),
    )


def gps_raw_int(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    """The receiver's latest sample as it measured it (noise and all), as PX4 forwards sensor_gps."""
    g = s.gps
    if g is None or s.time_us - g.time_us > _GPS_STALE_US:  # none yet, or the receiver fell silent (off)
        return mavlink.MAVLink_gps_raw_int_message(s.time_us, GpsFixType.NO_FIX, 0, 0, 0, UINT16_MAX, UINT16_MAX,
                                                   UINT16_MAX, UINT16_MAX, 0)
    lat, lon, alt = s.origin.to_global(*g.pos_ned_m)
    vn, ve, _ = g.vel_ned_mps
    ground_mps = math.hypot(vn, ve)
    cog_cdeg = int(round(math.degrees(math.atan2(ve, vn)) % 360.0 * 100)) % 36000 if ground_mps > 0.1 else UINT16_MAX
    return mavlink.MAVLink_gps_raw_int_message(
        g.time_us, g.fix_type, _deg_e7(lat), _deg_e7(lon), int(alt * 1000),
        int(_GPS_HDOP * 100), int(_GPS_VDOP * 100), int(ground_mps * 100), cog_cdeg, g.satellites,
        int(alt * 1000), int(g.eph_m * 1000), int(g.epv_m * 1000), int(g.speed_accuracy_mps * 1000),
    )


def estimator_status(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    e = s.estimator
    if e is None:
        return mavlink.MAVLink_estimator_status_message(s.time_us, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return mavlink.MAVLink_estimator_status_message(
        s.time_us, int(e.flags), e.vel_test_ratio, e.pos_horiz_test_ratio, e.pos_vert_test_ratio, 0.0, 0.0, 0.0,
        e.pos_horiz_accuracy_m, e.pos_vert_accuracy_m,
    )


def home_position(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    n, e, d = s.home.pos_ned_m
    lat, lon, alt = s.origin.to_global(n, e, d)
    half_yaw = s.home.yaw_rad / 2.0
    q = (math.cos(half_yaw), 0.0, 0.0, math.sin(half_yaw))
    return mavlink.MAVLink_home_position_message(
        _deg_e7(lat), _deg_e7(lon), int(alt * 1000), n, e, d, q, 0.0, 0.0, 0.0, s.time_us
    )


def orbit_execution_status(s: VehicleSnapshot) -> mavlink.MAVLink_message | None:
    """Only while orbiting, as PX4 sends it from each orbit_status: the centre in MAV_FRAME_GLOBAL, AMSL."""
    if s.orbit is None:
        return None
    lat, lon, alt = s.origin.to_global(*s.orbit.centre_ned_m)
    return mavlink.MAVLink_orbit_execution_status_message(s.time_us, s.orbit.radius_m, MavFrame.GLOBAL,
                                                          _deg_e7(lat), _deg_e7(lon), alt)


def landed_state(s: VehicleSnapshot) -> int:
    """MAV_LANDED_STATE the way PX4's land detector and navigator report it."""
    if s.landed:
        return MavLandedState.ON_GROUND
    if s.mode is FlightMode.TAKEOFF:
        return MavLandedState.TAKEOFF
    if s.mode is FlightMode.LAND:
        return MavLandedState.LANDING
    return MavLandedState.IN_AIR


def extended_sys_state(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_extended_sys_state_message(MavVtolState.UNDEFINED, landed_state(s))


def vfr_hud(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    vn, ve, vd = s.state.vel_ned_mps
    _, _, alt = s.origin.to_global(*s.state.pos_ned_m)
    throttle = int(round(100.0 * sum(s.state.rotor_cmd) / len(s.state.rotor_cmd)))
    ground = math.hypot(vn, ve)
    return mavlink.MAVLink_vfr_hud_message(ground, ground, _heading_cdeg(s) // 100, throttle, alt, -vd)


def altitude(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    d = s.state.pos_ned_m[2]
    amsl = s.origin.ref_alt_m - d
    relative = s.home.pos_ned_m[2] - d
    return mavlink.MAVLink_altitude_message(s.time_us, amsl, amsl, -d, relative, math.nan, math.nan)


def battery_status(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    """Per-cell voltages (the pack's voltage over its cells, as PX4 fills them for an analog pack), the
    charge drawn and left, and PX4's warning level as charge_state."""
    b = s.battery
    cells = min(b.cells, _BATTERY_CELL_FIELDS)
    voltages = [int(b.voltage_v / b.cells * 1000)] * cells + [UINT16_MAX] * (_BATTERY_CELL_FIELDS - cells)
    return mavlink.MAVLink_battery_status_message(
        0, MavBatteryFunction.ALL, MavBatteryType.LIPO, INT16_MAX, voltages,
        int(b.current_a * 100), int(b.consumed_mah), -1, _percent(b.remaining_frac), 0, int(b.warning),
    )


def highres_imu(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    st = s.state
    an, ae, ad = st.acc_ned_mps2
    ax, ay, az = quat_rotate_inverse(st.q_wxyz, (an, ae, ad - GRAVITY_MPS2))  # specific force, as an IMU reads
    mx, my, mz = quat_rotate_inverse(st.q_wxyz, _MAG_NED_GAUSS)
    p, q, r = st.rate_frd_radps
    amsl = s.origin.ref_alt_m - st.pos_ned_m[2]
    pressure_hpa = _SEA_LEVEL_HPA * (1.0 - 2.25577e-5 * amsl) ** 5.25588
    return mavlink.MAVLink_highres_imu_message(
        s.time_us, ax, ay, az, p, q, r, mx, my, mz, pressure_hpa, 0.0, amsl, 25.0, 0x1FFF
    )


def servo_output_raw(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    pwm = [int(1000 + 1000 * u) if s.armed else 900 for u in s.state.rotor_cmd]
    return mavlink.MAVLink_servo_output_raw_message(s.time_us & 0xFFFFFFFF, 0, *pwm, 0, 0, 0, 0)


def mission_current_none(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    """MISSION_CURRENT while no mission component is wired: no mission (total = UINT16_MAX)."""
    return mavlink.MAVLink_mission_current_message(0, UINT16_MAX, MissionState.NO_MISSION, 0)


def system_time(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    unix_us = s.epoch_unix_us + s.time_us if s.epoch_unix_us else 0
    return mavlink.MAVLink_system_time_message(unix_us, _time_ms(s) & 0xFFFFFFFF)


def autopilot_version(s: VehicleSnapshot) -> mavlink.MAVLink_message:
    return mavlink.MAVLink_autopilot_version_message(
        CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, _UID_BASE + s.system_id
    )


def statustext(severity: int, text: str) -> list[mavlink.MAVLink_message]:
    """STATUSTEXT, split into 50-byte chunks (sharing a non-zero id) when longer."""
    data = text.encode("utf-8", errors="replace")
    if len(data) <= _STATUSTEXT_CHUNK:
        return [mavlink.MAVLink_statustext_message(severity, data)]
    chunks = [data[i : i + _STATUSTEXT_CHUNK] for i in range(0, len(data), _STATUSTEXT_CHUNK)]
    text_id = (zlib.crc32(data) & 0xFFFF) or 1
    return [mavlink.MAVLink_statustext_message(severity, chunk, text_id, seq) for seq, chunk in enumerate(chunks)]


Builder = Callable[[VehicleSnapshot], mavlink.MAVLink_message | None]
"""None: nothing to send now (ORBIT_EXECUTION_STATUS while not orbiting)."""
BUILDERS: dict[int, Builder] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: heartbeat,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: sys_status,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: attitude,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: attitude_quaternion,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: local_position_ned,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: global_position_int,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: gps_raw_int,
    mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS: estimator_status,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: home_position,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: extended_sys_state,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: vfr_hud,
    mavlink.MAVLINK_MSG_ID_ALTITUDE: altitude,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: battery_status,
    mavlink.MAVLINK_MSG_ID_HIGHRES_IMU: highres_imu,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: servo_output_raw,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: mission_current_none,
    mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS: orbit_execution_status,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: system_time,
    mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION: autopilot_version,
}
