"""Land detector: landed / maybe-landed / ground-contact from the vehicle state and the thrust (PX4's
MulticopterLandDetector, simplified).

- ground contact: no vertical movement (|v_down| < LNDMC_Z_VEL_MAX) while the thrust is low
  (below MPC_THR_MIN + 30 % of the way to hover thrust) or while a descent is commanded that is
  clearly faster than that (at least 1.1 LNDMC_Z_VEL_MAX, as PX4's `_in_descend`): a vehicle told to
  sink that does not sink stands on something. A slow descent along a trajectory is not a landing;
- maybe landed: ground contact, no horizontal movement (< LNDMC_XY_VEL_MAX) and no rotation
  (every body rate < LNDMC_ROT_MAX);
- landed: maybe landed without a break for LNDMC_TRIG_TIME; any break clears it at once,
  so a takeoff is seen on the first step that moves (the thrust rising above low).
While landed the vertical speed may reach LANDED_Z_VEL_FACTOR x LNDMC_Z_VEL_MAX: the detector
reads the estimate, whose vertical velocity at rest is noisy (PX4 widens the same threshold
by the same factor right after arming), so a vehicle standing still stays landed.
Pure: simulated time comes in as now_us. Thresholds are read from the ParamStore when it
changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.params import ParamStore
from sim.quadrotor import QuadState, VehicleParams

LOW_THRUST_FRACTION = 0.3
"""How far from MPC_THR_MIN towards hover thrust still counts as low thrust (PX4's 0.3)."""
DESCEND_FACTOR = 1.1
"""A commanded descent counts once it is this many times LNDMC_Z_VEL_MAX (PX4's 1.1)."""
LANDED_Z_VEL_FACTOR = 2.5


@dataclass(frozen=True, slots=True)
class LandState:
    ground_contact: bool
    maybe_landed: bool
    landed: bool


class LandDetector:
    def __init__(self, params: ParamStore, vehicle: VehicleParams) -> None:
        self._params = params
        self._hover_thrust = vehicle.hover_cmd
        self._params_version = -1
        self.reset()

    def reset(self, landed: bool = True) -> None:
        """Start landed (on the ground at boot) or in the air."""
        self._maybe_since_us: int | None = None
        self.state = LandState(landed, landed, landed)

    def update(self, state: QuadState, thrust_norm: float, descent_sp_mps: float, now_us: int) -> LandState:
        """descent_sp_mps: the commanded down velocity (m/s, NED; 0 or NaN when none is commanded)."""
        if self._params.version != self._params_version:
            self._read_params()
        vn, ve, vd = state.vel_ned_mps
        low_thrust = thrust_norm < self._low_thrust
        descending = descent_sp_mps >= DESCEND_FACTOR * self._z_vel_max  # False for NaN
        z_vel_max = self._z_vel_max * (LANDED_Z_VEL_FACTOR if self.state.landed else 1.0)
        ground_contact = abs(vd) < z_vel_max and (low_thrust or descending)
        still = math.hypot(vn, ve) < self._xy_vel_max and all(abs(r) < self._rot_max for r in state.rate_frd_radps)
        maybe_landed = ground_contact and still
        landed = self.state.landed
        if not maybe_landed:
            self._maybe_since_us = None
            landed = False
        elif self._maybe_since_us is None:
            self._maybe_since_us = now_us
        elif now_us - self._maybe_since_us >= self._trigger_us:
            landed = True
        self.state = LandState(ground_contact, maybe_landed, landed)
        return self.state

    def _read_params(self) -> None:
        self._params_version = self._params.version
        get = self._params.get
        thr_min = get("MPC_THR_MIN")
        self._low_thrust = thr_min + LOW_THRUST_FRACTION * (self._hover_thrust - thr_min)
        self._z_vel_max = get("LNDMC_Z_VEL_MAX")
        self._xy_vel_max = get("LNDMC_XY_VEL_MAX")
        self._rot_max = math.radians(get("LNDMC_ROT_MAX"))
        self._trigger_us = round(get("LNDMC_TRIG_TIME") * 1e6)
