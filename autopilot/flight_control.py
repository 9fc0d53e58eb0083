"""FlightControl: the cascade wired at its loop rates, fed by a TrajectorySetpoint, on simulated time.

Loop rates (PX4 runs its rate loop at the gyro rate and the slower loops below it):
- rate loop and mixer: RATE_LOOP_HZ, the physics rate (500 Hz): every physics step;
- attitude loop: ATTITUDE_LOOP_HZ (250 Hz);
- position and velocity loops and thrust/attitude setpoint: POSITION_LOOP_HZ (100 Hz).
A loop runs when its period is due on `now_us`, with dt the time since it last ran; between
runs of the rate loop, update returns the previous rotor commands.

Gains and limits come from the ParamStore; the store's change counter is compared on every
call, so a changed parameter takes effect on the next control step. TH_GAIN_PRESET = 1
replaces the gain parameters by the seed paper's gains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from autopilot.control.allocation import ControlAllocator
from autopilot.control.attitude import AttitudeControl
from autopilot.control.position import PositionControl
from autopilot.control.rate import RateControl
from autopilot.control.setpoint import TrajectorySetpoint
from autopilot.control.thrust_attitude import ThrustAttitude
from autopilot.control.velocity import VelocityControl
from autopilot.params import ParamStore
from autopilot.params.tables.control import GAIN_PRESET_PAPER, PAPER_GAINS
from sim import vec3
from sim.frames import quat_yaw
from sim.quadrotor import PHYSICS_RATE_HZ, VehicleParams
from sim.vec3 import Vec3

RATE_LOOP_HZ = PHYSICS_RATE_HZ
ATTITUDE_LOOP_HZ = 250
POSITION_LOOP_HZ = 100

Quat = tuple[float, float, float, float]
Rotors = tuple[float, float, float, float]


class ControlledState(Protocol):
    """What the cascade reads of the vehicle's state: the estimator's Estimate or a QuadState (NED, FRD, SI)."""

    @property
    def pos_ned_m(self) -> Vec3: ...
    @property
    def vel_ned_mps(self) -> Vec3: ...
    @property
    def acc_ned_mps2(self) -> Vec3: ...
    @property
    def q_wxyz(self) -> Quat: ...
    @property
    def rate_frd_radps(self) -> Vec3: ...


@dataclass(frozen=True, slots=True)
class ControlSnapshot:
    """The cascade's latest internal setpoints, for telemetry and logs (NED, FRD body, SI units)."""

    vel_sp_ned_mps: Vec3
    acc_sp_ned_mps2: Vec3
    q_sp_wxyz: Quat
    rate_sp_frd_radps: Vec3
    torque_norm_frd: Vec3
    thrust_norm: float
    rotor_cmd: Rotors


class FlightControl:
    def __init__(self, params: ParamStore, vehicle: VehicleParams) -> None:
        """params must come from ParamStore.default(vehicle) (or a copy of it): the vehicle's own
        parameter defaults (its rate gains) are checked here, because the wrong ones crash it."""
        for name, value in vehicle.param_defaults:
            if params.spec(name).default != value:
                raise ValueError(f"the parameter store was not made for vehicle {vehicle.name!r} "
                                 f"({name} default {params.spec(name).default}, the preset's {value}): "
                                 f"use ParamStore.default(vehicle)")
        self._params = params
        self._vehicle = vehicle
        g = vehicle.gravity_mps2
        self._full_thrust_n = 4.0 * vehicle.rotor_thrust_max_n
        self._position = PositionControl()
        self._velocity = VelocityControl(g)
        self._thrust_attitude = ThrustAttitude(vehicle.mass_kg, self._full_thrust_n, g)
        self._attitude = AttitudeControl()
        self._rate = RateControl()
        self._allocator = ControlAllocator(vehicle)
        self._position_timer = LoopTimer(POSITION_LOOP_HZ)
        self._attitude_timer = LoopTimer(ATTITUDE_LOOP_HZ)
        self._rate_timer = LoopTimer(RATE_LOOP_HZ)
        self._params_version = -1
        self.reset()

    def reset(self) -> None:
        """Forget integrators, filters, the held heading and the loop schedule."""
        for stage in (self._position, self._velocity, self._thrust_attitude, self._attitude, self._rate):
            stage.reset()
        for timer in (self._position_timer, self._attitude_timer, self._rate_timer):
            timer.reset()
        self._yaw_hold_rad = math.nan
        self._vel_sp: Vec3 = (0.0, 0.0, 0.0)
        self._acc_sp: Vec3 = (0.0, 0.0, 0.0)
        self._q_sp: Quat = (1.0, 0.0, 0.0, 0.0)
        self._yawspeed_ff = 0.0
        self._rate_sp: Vec3 = (0.0, 0.0, 0.0)
        self._torque: Vec3 = (0.0, 0.0, 0.0)
        self._thrust = 0.0
        self._rotor_cmd: Rotors = (0.0, 0.0, 0.0, 0.0)

    @property
    def snapshot(self) -> ControlSnapshot:
        return ControlSnapshot(self._vel_sp, self._acc_sp, self._q_sp, self._rate_sp, self._torque,
                               self._thrust, self._rotor_cmd)

    def update(self, state: ControlledState, setpoint: TrajectorySetpoint, now_us: int) -> Rotors:
        """Rotor commands in [0, 1] for this step; runs each loop whose period is due at now_us."""
        if self._params.version != self._params_version:
            self._apply_params()
        dt_s = self._position_timer.due(now_us)
        if dt_s is not None:
            self._run_position(state, setpoint, dt_s)
        if self._attitude_timer.due(now_us) is not None:
            self._rate_sp = self._attitude.update(state.q_wxyz, self._q_sp, self._yawspeed_ff)
        dt_s = self._rate_timer.due(now_us)
        if dt_s is not None:
            self._torque = self._rate.update(state.rate_frd_radps, self._rate_sp, dt_s, self._allocator.saturation)
            self._rotor_cmd = self._allocator.allocate(self._thrust, self._torque)
        return self._rotor_cmd

    def _run_position(self, state: ControlledState, sp: TrajectorySetpoint, dt_s: float) -> None:
        self._vel_sp = self._position.update(state.pos_ned_m, state.vel_ned_mps, sp.pos_ned_m, sp.vel_ned_mps)
        self._acc_sp = self._velocity.update(state.vel_ned_mps, state.acc_ned_mps2, self._vel_sp,
                                             sp.acc_ned_mps2, dt_s)
        yaw_sp = self._yaw_setpoint(state, sp, dt_s)
        self._thrust, self._q_sp = self._thrust_attitude.update(self._acc_sp, yaw_sp)

    def _yaw_setpoint(self, state: ControlledState, sp: TrajectorySetpoint, dt_s: float) -> float:
        """The setpoint's yaw, or a held heading that the yaw-speed feed-forward turns."""
        self._yawspeed_ff = 0.0 if math.isnan(sp.yawspeed_radps) else sp.yawspeed_radps
        if not math.isnan(sp.yaw_rad):
            self._yaw_hold_rad = math.nan
            return sp.yaw_rad
        if math.isnan(self._yaw_hold_rad):
            self._yaw_hold_rad = quat_yaw(state.q_wxyz)
        self._yaw_hold_rad += self._yawspeed_ff * dt_s
        return self._yaw_hold_rad

    def _apply_params(self) -> None:
        self._params_version = self._params.version
        get = self._params.get
        gain = (lambda name: PAPER_GAINS[name]) if get("TH_GAIN_PRESET") == GAIN_PRESET_PAPER else get
        self._position.set_gains(gain("MPC_XY_P"), gain("MPC_Z_P"), gain("TH_XY_POS_D"), gain("TH_Z_POS_D"))
        self._position.set_velocity_limits(get("MPC_XY_VEL_MAX"), get("MPC_Z_VEL_MAX_UP"), get("MPC_Z_VEL_MAX_DN"))
        self._velocity.set_gains(gain("MPC_XY_VEL_P_ACC"), gain("MPC_XY_VEL_I_ACC"), gain("MPC_XY_VEL_D_ACC"),
                                 gain("MPC_Z_VEL_P_ACC"), gain("MPC_Z_VEL_I_ACC"), gain("MPC_Z_VEL_D_ACC"))
        force_per_thrust = self._full_thrust_n / self._vehicle.mass_kg
        self._velocity.set_limits(get("TH_ACC_MAX"), math.radians(get("MPC_TILTMAX_AIR")),
                                  get("MPC_THR_MIN") * force_per_thrust, get("MPC_THR_MAX") * force_per_thrust,
                                  get("MPC_ACC_HOR_MAX"))
        self._thrust_attitude.set_thrust_limits(get("MPC_THR_MIN"), get("MPC_THR_MAX"))
        self._attitude.set_gains(gain("MC_ROLL_P"), gain("MC_PITCH_P"), gain("MC_YAW_P"))
        self._attitude.set_rate_limits(math.radians(get("MC_ROLLRATE_MAX")), math.radians(get("MC_PITCHRATE_MAX")),
                                       math.radians(get("MC_YAWRATE_MAX")))
        axes = ("ROLLRATE", "PITCHRATE", "YAWRATE")
        self._rate.set_gains(*(vec3.as_vec3(gain(f"MC_{a}_{term}") for a in axes) for term in "PID"))
        self._rate.set_integrator_limits((get("MC_RR_INT_LIM"), get("MC_PR_INT_LIM"), get("MC_YR_INT_LIM")))
        self._rate.set_derivative_cutoff(get("IMU_DGYRO_CUTOFF"))


class LoopTimer:
    """When a loop running at rate_hz is due on simulated time, on a fixed schedule."""

    def __init__(self, rate_hz: int) -> None:
        self._period_us = 1_000_000 // rate_hz
        self.reset()

    def reset(self) -> None:
        self._next_us: int | None = None
        self._last_us: int | None = None

    def due(self, now_us: int) -> float | None:
        """None if not yet due; else the seconds since the last run (the period on the first).

        A loop that fell a whole period behind restarts its schedule from now rather than bursting."""
        if self._next_us is not None and now_us < self._next_us:
            return None
        period = self._period_us
        last, self._last_us = self._last_us, now_us
        behind = self._next_us is None or now_us - self._next_us >= period
        self._next_us = now_us + period if behind else self._next_us + period  # type: ignore[operator]
        return period * 1e-6 if last is None or now_us <= last else (now_us - last) * 1e-6
