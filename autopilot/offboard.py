"""OffboardInput: streamed SET_POSITION_TARGET_* setpoints for OFFBOARD mode, with stream-loss detection (pure).

As PX4's mavlink_receiver: each field the type_mask does not ignore becomes part of the
setpoint and each ignored one is NaN (not controlled), so position, velocity and acceleration
given together are all used, the latter two as feed-forward. Frames: MAV_FRAME_LOCAL_NED;
MAV_FRAME_BODY_NED for velocity and acceleration (rotated by the vehicle's yaw when flown; a
position there is ignored, as PX4 does); SET_POSITION_TARGET_GLOBAL_INT in the global frames,
AMSL or relative to home. A setpoint with the FORCE bit and an acceleration is refused.

A position outside the geofence (the world's walls, GF_MAX_*, the uploaded fence) is refused and
counted like any unusable setpoint, and said once (a STATUSTEXT naming the wall) for each run of
such setpoints; the vehicle keeps flying the last usable one, so a stream that strays beyond a wall never flies into it.

The commander may engage OFFBOARD only while the stream is faster than 2 Hz (the newest
setpoint is younger than 0.5 s); once the newest is older than COM_OF_LOSS_T, `setpoint`
returns None and the commander runs its failsafe.
"""

import math
from dataclasses import dataclass

from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.flight_area import TargetArea
from autopilot.mission.geometry import MissionFrames
from autopilot.telemetry.messages import statustext
from autopilot.types import ParamReader
from sim import vec3
from sim.frames import quat_yaw
from sim.mavlink import GLOBAL_FRAMES, MavFrame, MAVLinkMessage, MavSeverity, PositionTargetTypemask
from sim.quadrotor import QuadState
from sim.vec3 import Vec3

NAN = math.nan
ENGAGE_MAX_AGE_US = 500_000
"""Entering OFFBOARD needs a setpoint younger than this: a stream faster than 2 Hz."""

_MASK = PositionTargetTypemask
IGNORE_ALL_POSITION = _MASK.X_IGNORE | _MASK.Y_IGNORE | _MASK.Z_IGNORE


@dataclass(frozen=True, slots=True)
class _Target:
    """One received setpoint; vel/acc are in the body-yaw frame when `body` is set."""

    pos_ned_m: Vec3
    vel_mps: Vec3
    acc_mps2: Vec3
    yaw_rad: float
    yawspeed_radps: float
    body: bool
    received_us: int


class OffboardInput:
    """Holds the newest valid offboard setpoint addressed to (sysid, compid); `rejected` counts refused ones.
    `area` (None: anywhere) is where a position setpoint may lie."""

    def __init__(self, sysid: int, compid: int, frames: MissionFrames, params: ParamReader,
                 area: TargetArea | None = None) -> None:
        self._sysid, self._compid = sysid, compid
        self._frames, self._params, self._area = frames, params, area
        self._target: _Target | None = None
        self._refusing = False
        self.rejected = 0

    def on_message(self, msg, now_us: int) -> list[MAVLinkMessage]:
        """Take a SET_POSITION_TARGET_LOCAL_NED or _GLOBAL_INT; anything unusable is counted and dropped.
        Returns the STATUSTEXT that explains the first of a run of out-of-world setpoints."""
        if msg.target_system != self._sysid or msg.target_component not in (self._compid, 0):
            return []
        target = self._parse(msg, now_us)
        outside = None
        if target is not None and self._area is not None:
            outside = self._area.point_problem(target.pos_ned_m)
        if target is None or outside is not None:
            self.rejected += 1
            if outside is None or self._refusing:
                return []
            self._refusing = True
            return statustext(MavSeverity.WARNING, f"Offboard setpoint rejected: {outside}")
        self._target, self._refusing = target, False
        return []

    def engage_refusal(self, now_us: int) -> str | None:
        if self._target is None:
            return "no offboard setpoints received: stream SET_POSITION_TARGET_LOCAL_NED first"
        age_us = now_us - self._target.received_us
        if age_us >= ENGAGE_MAX_AGE_US:
            return f"offboard setpoint stream too slow: the last arrived {age_us * 1e-6:.1f} s ago (needs > 2 Hz)"
        return None

    def setpoint(self, state: QuadState, now_us: int) -> TrajectorySetpoint | None:
        target = self._target
        if target is None or now_us - target.received_us > self._params.get("COM_OF_LOSS_T") * 1e6:
            return None
        vel, acc = target.vel_mps, target.acc_mps2
        if target.body:
            yaw = quat_yaw(state.q_wxyz)
            vel, acc = _yaw_rotated(vel, yaw), _yaw_rotated(acc, yaw)
        return TrajectorySetpoint(target.pos_ned_m, vel, acc, target.yaw_rad, target.yawspeed_radps)

    def _parse(self, msg, now_us: int) -> _Target | None:
        mask = msg.type_mask
        acc = _masked((msg.afx, msg.afy, msg.afz), mask, _MASK.AX_IGNORE)
        if mask & _MASK.FORCE_SET and not all(math.isnan(a) for a in acc):
            return None
        pos = self._position(msg, mask)
        if pos is None:
            return None
        vel = _masked((msg.vx, msg.vy, msg.vz), mask, _MASK.VX_IGNORE)
        yaw = NAN if mask & _MASK.YAW_IGNORE else msg.yaw
        yaw_rate = NAN if mask & _MASK.YAW_RATE_IGNORE else msg.yaw_rate
        if any(math.isinf(v) for v in (*pos, *vel, *acc, yaw, yaw_rate)):
            return None
        return _Target(pos, vel, acc, yaw, yaw_rate, msg.coordinate_frame == MavFrame.BODY_NED, now_us)

    def _position(self, msg, mask: int) -> Vec3 | None:
        """The position setpoint in local NED (NaN where ignored), or None for an unusable frame or value."""
        frame = msg.coordinate_frame
        if msg.get_type() != "SET_POSITION_TARGET_GLOBAL_INT":
            if frame == MavFrame.LOCAL_NED:
                return _masked((msg.x, msg.y, msg.z), mask, _MASK.X_IGNORE)
            return (NAN, NAN, NAN) if frame == MavFrame.BODY_NED else None
        if frame not in GLOBAL_FRAMES:
            return None
        if mask & IGNORE_ALL_POSITION == IGNORE_ALL_POSITION:
            return (NAN, NAN, NAN)
        if not (abs(msg.lat_int) <= 90 * 10**7 and abs(msg.lon_int) <= 180 * 10**7 and math.isfinite(msg.alt)):
            return None
        return _masked(self._frames.position_ned_m(frame, msg.lat_int, msg.lon_int, msg.alt), mask, _MASK.X_IGNORE)


def _masked(values: Vec3, mask: int, first_bit: int) -> Vec3:
    """values with NaN where type_mask ignores them (bits first_bit, 2*first_bit, 4*first_bit)."""
    return vec3.as_vec3(NAN if mask & (first_bit << i) else float(v) for i, v in enumerate(values))


def _yaw_rotated(v: Vec3, yaw_rad: float) -> Vec3:
    """A body-yaw-frame vector (forward, right, down) in NED."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])
