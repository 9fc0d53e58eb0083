"""The state estimator: attitude (Mahony) and position/velocity (Kalman) from the simulated sensors (pure).

    from autopilot.estimator import Estimator
    estimator = Estimator(gravity_mps2)
    estimator.update(imu, dt_s) ; estimator.fuse_gps(gps) ; estimator.fuse_baro(baro) ; estimator.fuse_heading(h)
    estimator.estimate      # the controller's input, in place of the true QuadState
"""

from autopilot.estimator.estimator import CHI2_GATE_1DOF, CHI2_GATE_3DOF, GATE_PROBABILITY, Estimator, EstimatorConfig
from autopilot.estimator.status import Estimate, EstimatorFlags, EstimatorStatus

__all__ = [
    "CHI2_GATE_1DOF",
    "CHI2_GATE_3DOF",
    "GATE_PROBABILITY",
    "Estimate",
    "Estimator",
    "EstimatorConfig",
    "EstimatorFlags",
    "EstimatorStatus",
]
