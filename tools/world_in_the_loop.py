"""WorldInTheLoop: the vehicle's StateEstimation between the simulator and the controller, for benchmarks.

An Observer for tools.closed_loop.track: before each control update it runs the autopilot's own
per-step world and estimator stepping (autopilot/state_estimation.py: wind onto the simulator,
sensors from the true state, fusion) and returns the estimate for the controller to fly on.
It reports the estimator's position error against the truth (RMS and maximum). Seeded: the
same seed gives the same gusts and noise.
"""

from __future__ import annotations

from autopilot.estimator import Estimate
from autopilot.params import ParamStore
from autopilot.state_estimation import StateEstimation
from sim.quadrotor import QuadrotorSim, QuadState, VehicleParams
from sim.vec3 import Vec3


class WorldInTheLoop:
    def __init__(self, vehicle: VehicleParams, start_ned_m: Vec3, seed: int, wind_mps: float = 0.0,
                 wind_from_deg: float = 0.0, turbulence_mps: float = 0.0, noise_scale: float = 1.0) -> None:
        store = ParamStore.default(vehicle)
        store.set_many({"SIM_WIND_SPD": wind_mps, "SIM_WIND_DIR": wind_from_deg, "SIM_WIND_TURB": turbulence_mps,
                        "TH_SENS_NOISE": noise_scale})
        boot = QuadState(0, start_ned_m, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                         (0.0, 0.0, 0.0, 0.0))
        self.estimation = StateEstimation(vehicle, store, boot, seed)

    @property
    def rms_error_m(self) -> float:
        return self.estimation.position_error.rms_m

    @property
    def max_error_m(self) -> float:
        return self.estimation.position_error.max_m

    def observe(self, sim: QuadrotorSim) -> Estimate:
        self.estimation.step(sim)
        return self.estimation.control_state
