"""The reference of PX4's Orbit mode (FlightTaskOrbit): fly onto a circle, then around it (pure).

    orbit = OrbitReference(OrbitLimits(), pos_ned_m, yaw_rad)      # activation: PX4's defaults
    orbit.command(radius_m=10.0, velocity_mps=2.0, yaw_behaviour=OrbitYaw.FRONT_TO_CENTER,
                  centre_ne_m=(n, e), centre_down_m=d, yaw_rad=yaw)   # MAV_CMD_DO_ORBIT; NaN keeps a value
    setpoint = orbit.setpoint(pos_ned_m, vel_ned_mps, now_us)        # a TrajectorySetpoint each control step

As PX4: activation orbits the vehicle's own position at 1 m and 1 m/s. The radius's sign is the
direction (positive clockwise seen from above), its size is clipped to [1 m, MC_ORBIT_RAD_MAX]; the
speed is clipped to 10 m/s and lowered, never the radius, until the centripetal acceleration v^2 / r
stays below 2 m/s^2. Off the circle (more than 1 m from the radius, or more than NAV_MC_ALT_RAD from
the centre's altitude) the vehicle approaches the nearest point of the circle at the centre's
altitude in a straight line, facing the centre, at up to MPC_XY_CRUISE with MPC_ACC_HOR to speed up
and to stop (PX4's PositionSmoothing also limits jerk; this profile does not). On the circle the
setpoint is PX4's: tangential velocity plus a radial correction, centripetal acceleration
feed-forward, the centre's altitude, and the heading of ORBIT_YAW_BEHAVIOUR (MAV_CMD_DO_ORBIT
param3), slewed at MPC_YAWRAUTO_MAX. NED metres, seconds, radians; times in microseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from autopilot.control.setpoint import NAN, NAN3, TrajectorySetpoint, Vec3


class OrbitYaw(IntEnum):
    """MAVLink's ORBIT_YAW_BEHAVIOUR."""

    FRONT_TO_CENTER = 0
    HOLD_INITIAL_HEADING = 1
    UNCONTROLLED = 2
    FRONT_TANGENT = 3
    RC_CONTROLLED = 4
    """Without a stick the heading is held where it is."""


@dataclass(frozen=True, slots=True)
class OrbitLimits:
    """FlightTaskOrbit's constants and the parameters it reads (PX4 defaults where treehop has none)."""

    radius_min_m: float = 1.0
    radius_max_m: float = 1000.0
    """MC_ORBIT_RAD_MAX."""
    velocity_max_mps: float = 10.0
    centripetal_acc_max_mps2: float = 2.0
    on_circle_m: float = 1.0
    """How far from the radius the vehicle still counts as on the circle."""
    on_altitude_m: float = 0.3
    """NAV_MC_ALT_RAD."""
    approach_speed_mps: float = 3.0
    """MPC_XY_CRUISE."""
    approach_acc_mps2: float = 1.0
    """MPC_ACC_HOR."""
    yawrate_max_radps: float = math.radians(45.0)
    """MPC_YAWRAUTO_MAX."""


_ACTIVATION_RADIUS_M = 1.0
_ACTIVATION_VELOCITY_MPS = 1.0


class OrbitReference:
    """One orbit from its activation on; see the module docstring."""

    def __init__(self, limits: OrbitLimits, pos_ned_m: Vec3, yaw_rad: float) -> None:
        self.limits = limits
        self.centre_ned_m: Vec3 = pos_ned_m
        self.yaw_behaviour = OrbitYaw.FRONT_TO_CENTER
        self.radius_m, self.velocity_mps = self._sanitised(_ACTIVATION_RADIUS_M, _ACTIVATION_VELOCITY_MPS)
        self._initial_yaw_rad = yaw_rad
        self._yaw_sp_rad = yaw_rad
        self._last_us: int | None = None
        self._approach_ref_ned_m: Vec3 | None = None
        self._approach_speed_mps = 0.0

    @property
    def signed_radius_m(self) -> float:
        """MAVLink's radius: positive when the vehicle goes clockwise seen from above (ORBIT_EXECUTION_STATUS)."""
        return math.copysign(self.radius_m, self.velocity_mps)

    @property
    def in_approach(self) -> bool:
        return self._approach_ref_ned_m is not None

    def command(self, radius_m: float = NAN, velocity_mps: float = NAN, yaw_behaviour: float = NAN,
                centre_ne_m: tuple[float, float] = (NAN, NAN), centre_down_m: float = NAN,
                yaw_rad: float = NAN) -> None:
        """MAV_CMD_DO_ORBIT's parameters (centre already in local NED); a NaN keeps what was set."""
        clockwise = self.velocity_mps > 0.0
        radius, speed = self.radius_m, abs(self.velocity_mps)
        if math.isfinite(radius_m):
            clockwise, radius = radius_m > 0.0, abs(radius_m)
        if math.isfinite(velocity_mps):
            speed = velocity_mps
        self.radius_m, self.velocity_mps = self._sanitised(radius, speed if clockwise else -speed)
        if math.isfinite(yaw_behaviour) and int(yaw_behaviour) in OrbitYaw._value2member_map_:
            self.yaw_behaviour = OrbitYaw(int(yaw_behaviour))
        if math.isfinite(yaw_rad):
            self._initial_yaw_rad = yaw_rad
        n, e, d = self.centre_ned_m
        if math.isfinite(centre_ne_m[0]) and math.isfinite(centre_ne_m[1]):
            n, e = centre_ne_m
        if math.isfinite(centre_down_m):
            d = centre_down_m
        self.centre_ned_m = (n, e, d)

    def setpoint(self, pos_ned_m: Vec3, vel_ned_mps: Vec3, now_us: int) -> TrajectorySetpoint:
        """The setpoint for this control step (`vel_ned_mps` seeds the approach's speed)."""
        dt_s = 0.0 if self._last_us is None else max(0.0, (now_us - self._last_us) * 1e-6)
        self._last_us = now_us
        if self._on_circle(pos_ned_m):
            self._approach_ref_ned_m = None
            return self._circle(pos_ned_m, dt_s)
        if self._approach_ref_ned_m is None:
            self._approach_ref_ned_m = pos_ned_m
            self._approach_speed_mps = math.hypot(*vel_ned_mps)
        return self._approach(pos_ned_m, dt_s)

    # ----- the two phases -----------------------------------------------------------------

    def _circle(self, pos_ned_m: Vec3, dt_s: float) -> TrajectorySetpoint:
        cn, ce = pos_ned_m[0] - self.centre_ned_m[0], pos_ned_m[1] - self.centre_ned_m[1]
        distance_m = math.hypot(cn, ce)
        un, ue = (cn / distance_m, ce / distance_m) if distance_m > 0.0 else (1.0, 0.0)
        v, r = self.velocity_mps, self.radius_m
        radial_mps = r - distance_m  # PX4's proportional pull back onto the radius (gain 1/s)
        vel = (-ue * v + un * radial_mps, un * v + ue * radial_mps, 0.0)
        acc = (-un * v * v / r, -ue * v * v / r, NAN)
        yaw, yawspeed = self._circle_yaw(un, ue)
        return TrajectorySetpoint((NAN, NAN, self.centre_ned_m[2]), vel, acc, self._slewed(yaw, dt_s), yawspeed)

    def _circle_yaw(self, un: float, ue: float) -> tuple[float, float]:
        turn_radps = self.velocity_mps / self.radius_m
        if self.yaw_behaviour == OrbitYaw.HOLD_INITIAL_HEADING:
            return self._initial_yaw_rad, NAN
        if self.yaw_behaviour in (OrbitYaw.UNCONTROLLED, OrbitYaw.RC_CONTROLLED):
            return NAN, NAN
        if self.yaw_behaviour == OrbitYaw.FRONT_TANGENT:
            s = math.copysign(1.0, self.velocity_mps)
            return math.atan2(s * un, -s * ue), turn_radps
        return math.atan2(-ue, -un), turn_radps

    def _approach(self, pos_ned_m: Vec3, dt_s: float) -> TrajectorySetpoint:
        assert self._approach_ref_ned_m is not None
        ref = self._approach_ref_ned_m
        target = self._nearest_on_circle(ref)
        gap = tuple(t - p for t, p in zip(target, ref, strict=True))
        remaining_m = math.sqrt(sum(g * g for g in gap))
        lim = self.limits
        # Speed up at the acceleration limit, cruise, and slow so as to stop at the circle.
        speed = min(self._approach_speed_mps + lim.approach_acc_mps2 * dt_s, lim.approach_speed_mps,
                    math.sqrt(2.0 * lim.approach_acc_mps2 * remaining_m))
        self._approach_speed_mps = speed
        step_m = min(speed * dt_s, remaining_m)
        unit = tuple(g / remaining_m for g in gap) if remaining_m > 0.0 else (0.0, 0.0, 0.0)
        ref = (ref[0] + unit[0] * step_m, ref[1] + unit[1] * step_m, ref[2] + unit[2] * step_m)
        self._approach_ref_ned_m = ref
        vel = (unit[0] * speed, unit[1] * speed, unit[2] * speed)
        to_centre_n, to_centre_e = self.centre_ned_m[0] - pos_ned_m[0], self.centre_ned_m[1] - pos_ned_m[1]
        yaw = math.atan2(to_centre_e, to_centre_n) if math.hypot(to_centre_n, to_centre_e) > 0.0 else self._yaw_sp_rad
        return TrajectorySetpoint(ref, vel, NAN3, self._slewed(yaw, dt_s), NAN)

    # ----- helpers ------------------------------------------------------------------------

    def _nearest_on_circle(self, pos_ned_m: Vec3) -> Vec3:
        """The point of the circle nearest `pos_ned_m`, at the centre's altitude (north of a vehicle at the centre)."""
        n0, e0, d0 = self.centre_ned_m
        cn, ce = pos_ned_m[0] - n0, pos_ned_m[1] - e0
        distance_m = math.hypot(cn, ce)
        un, ue = (cn / distance_m, ce / distance_m) if distance_m > 0.0 else (1.0, 0.0)
        return (n0 + un * self.radius_m, e0 + ue * self.radius_m, d0)

    def _on_circle(self, pos_ned_m: Vec3) -> bool:
        n0, e0, d0 = self.centre_ned_m
        off_radius_m = abs(math.hypot(pos_ned_m[0] - n0, pos_ned_m[1] - e0) - self.radius_m)
        return off_radius_m < self.limits.on_circle_m and abs(pos_ned_m[2] - d0) < self.limits.on_altitude_m

    def _sanitised(self, radius_m: float, velocity_mps: float) -> tuple[float, float]:
        lim = self.limits
        radius_m = min(max(radius_m, lim.radius_min_m), lim.radius_max_m)
        velocity_mps = min(max(velocity_mps, -lim.velocity_max_mps), lim.velocity_max_mps)
        if velocity_mps * velocity_mps >= lim.centripetal_acc_max_mps2 * radius_m:
            # a small circle is safer than a fast one: lower the speed, keep the radius
            velocity_mps = math.copysign(math.sqrt(lim.centripetal_acc_max_mps2 * radius_m), velocity_mps)
        return radius_m, velocity_mps

    def _slewed(self, yaw_rad: float, dt_s: float) -> float:
        """The yaw setpoint moved towards `yaw_rad` by at most MPC_YAWRAUTO_MAX * dt (NaN passes through)."""
        if math.isnan(yaw_rad):
            return NAN
        error = (yaw_rad - self._yaw_sp_rad + math.pi) % (2.0 * math.pi) - math.pi
        max_step = self.limits.yawrate_max_radps * dt_s
        self._yaw_sp_rad = _wrap(self._yaw_sp_rad + min(max(error, -max_step), max_step))
        return self._yaw_sp_rad


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
