"""AttitudeFilter: a Mahony complementary filter on the gyro, corrected by the accelerometer and a heading.

The gyro is integrated (less its estimated bias). Two corrections pull the attitude:
- `correct_tilt_ned`: the specific force the IMU integrated over a window (rotated to NED by
  this estimate) against the one the GPS velocity change over the same window implies
  (dv - g dt). A multirotor's specific force is thrust, not gravity, whenever it accelerates,
  so comparing it with gravity alone would tilt the estimate in every turn; ArduPilot's DCM
  uses the GPS velocity's change the same way. Matching the same window removes the GPS delay.
- `update` with `level_with_gravity`: without GPS, the accelerometer's direction against
  gravity, Mahony's filter, with a small gain (a turn then tilts the estimate a little).
A heading sample pulls the yaw. Plain floats: `update` runs at the IMU rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.frames import quat_multiply, quat_normalize, quat_rotate_inverse, quat_yaw
from sim.vec3 import Vec3

Quat = tuple[float, float, float, float]

ACCEL_TRUST_BAND = (0.5, 1.5)
"""The accelerometer corrects the tilt only while |specific force| is within this band of g (not in a jolt)."""


@dataclass(frozen=True, slots=True)
class AttitudeGains:
    tilt_kp: float = 0.2
    """rad/s per unit error of the accelerometer-against-gravity correction (no GPS)."""
    tilt_ki: float = 0.02
    tilt_gps_gain: float = 0.1
    """Fraction of the GPS-window tilt error removed per GPS sample."""
    tilt_gps_ki: float = 0.01
    heading_kp: float = 0.5
    heading_ki: float = 0.01
    gyro_bias_max_radps: float = 0.1


class AttitudeFilter:
    def __init__(self, gravity_mps2: float, gains: AttitudeGains = AttitudeGains()) -> None:
        self._g = gravity_mps2
        self._gains = gains
        self.reset((1.0, 0.0, 0.0, 0.0))

    @property
    def q_wxyz(self) -> Quat:
        return self._q

    @property
    def gyro_bias_frd_radps(self) -> Vec3:
        return self._bias

    @property
    def rate_frd_radps(self) -> Vec3:
        """The last gyro sample less the estimated bias."""
        return self._rate

    def set_gains(self, gains: AttitudeGains) -> None:
        self._gains = gains

    def reset(self, q_wxyz: Quat) -> None:
        self._q = quat_normalize(q_wxyz)
        self._bias: Vec3 = (0.0, 0.0, 0.0)
        self._rate: Vec3 = (0.0, 0.0, 0.0)

    def update(self, gyro_frd_radps: Vec3, accel_frd_mps2: Vec3, dt_s: float, level_with_gravity: bool) -> None:
        """Integrate one IMU sample over dt_s; with level_with_gravity the accelerometer pulls the tilt."""
        b = self._bias
        wx, wy, wz = gyro_frd_radps[0] - b[0], gyro_frd_radps[1] - b[1], gyro_frd_radps[2] - b[2]
        self._rate = (wx, wy, wz)
        if level_with_gravity:
            correction = self._level(accel_frd_mps2, dt_s)
            if correction is not None:
                wx, wy, wz = wx + correction[0], wy + correction[1], wz + correction[2]
        self._q = _integrate(self._q, wx, wy, wz, dt_s)

    def _level(self, accel_frd_mps2: Vec3, dt_s: float) -> Vec3 | None:
        """Mahony's correction (the rate to add, rad/s) towards the accelerometer's down, and its bias
        update; None in a jolt. Only without GPS: with it, the IMU sample skips this."""
        fx, fy, fz = accel_frd_mps2
        f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        lo, hi = ACCEL_TRUST_BAND
        if not lo * self._g < f_norm < hi * self._g:
            return None
        ex, ey, ez = quat_rotate_inverse(self._q, (0.0, 0.0, -self._g))
        e_norm = math.sqrt(ex * ex + ey * ey + ez * ez)
        if not e_norm > 0.0:
            return None
        # The measured direction crossed with the expected one.
        s = 1.0 / (f_norm * e_norm)
        cx, cy, cz = (fy * ez - fz * ey) * s, (fz * ex - fx * ez) * s, (fx * ey - fy * ex) * s
        k, ki, b = self._gains.tilt_kp, self._gains.tilt_ki, self._bias
        self._bias = self._clamped_bias((b[0] - ki * cx * dt_s, b[1] - ki * cy * dt_s, b[2] - ki * cz * dt_s))
        return (k * cx, k * cy, k * cz)

    def correct_tilt_ned(self, imu_dv_ned: Vec3, gps_dv_ned: Vec3) -> None:
        """Rotate (in NED) the IMU's integrated specific force over a window towards the GPS's over the same one."""
        ax, ay, az = imu_dv_ned
        bx, by, bz = gps_dv_ned
        norm = math.sqrt((ax * ax + ay * ay + az * az) * (bx * bx + by * by + bz * bz))
        if not norm > 0.0:
            return
        k = self._gains.tilt_gps_gain / norm
        cx, cy, cz = k * (ay * bz - az * by), k * (az * bx - ax * bz), k * (ax * by - ay * bx)
        self._q = quat_normalize(quat_multiply((1.0, 0.5 * cx, 0.5 * cy, 0.5 * cz), self._q))
        ratio = self._gains.tilt_gps_ki / self._gains.tilt_gps_gain
        ex, ey, ez = quat_rotate_inverse(self._q, (cx, cy, cz))
        b = self._bias
        self._bias = self._clamped_bias((b[0] - ratio * ex, b[1] - ratio * ey, b[2] - ratio * ez))

    def fuse_heading(self, yaw_rad: float, dt_s: float) -> None:
        """Pull the yaw towards a heading sample; dt_s is the time since the previous one."""
        w, x, y, z = self._q
        error = math.remainder(yaw_rad - quat_yaw(self._q), math.tau)
        k, ki = self._gains.heading_kp, self._gains.heading_ki
        half = 0.5 * min(k * dt_s, 1.0) * error
        # A yaw about the world's down axis, premultiplied: (cos, 0, 0, sin) * q, a product of unit quaternions.
        c, s = math.cos(half), math.sin(half)
        w, x, y, z = self._q = (c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w)
        # The rate that yaw error asks for, (0, 0, ki * error * dt) in NED, in the body frame: R^T's third column.
        e = ki * error * dt_s
        b = self._bias
        self._bias = self._clamped_bias((b[0] - 2.0 * (x * z - w * y) * e, b[1] - 2.0 * (y * z + w * x) * e,
                                         b[2] - (1.0 - 2.0 * (x * x + y * y)) * e))

    def _clamped_bias(self, bias: Vec3) -> Vec3:
        m = self._gains.gyro_bias_max_radps
        bx, by, bz = bias
        if -m <= bx <= m and -m <= by <= m and -m <= bz <= m:
            return bias
        return (min(m, max(-m, bx)), min(m, max(-m, by)), min(m, max(-m, bz)))


def _integrate(q: Quat, wx: float, wy: float, wz: float, dt_s: float) -> Quat:
    """q advanced by the body rate (wx, wy, wz) over dt_s (first order), renormalised."""
    w, x, y, z = q
    h = 0.5 * dt_s
    nw = w + h * (-x * wx - y * wy - z * wz)
    nx = x + h * (w * wx + y * wz - z * wy)
    ny = y + h * (w * wy + z * wx - x * wz)
    nz = z + h * (w * wz + x * wy - y * wx)
    inv = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    return (nw * inv, nx * inv, ny * inv, nz * inv)
