"""Parameters of the cascaded flight controller and the land detector.

Defaults are treehop's tuned gains for the default vehicle (tello); a vehicle preset's
[param_defaults] replaces them for its airframe (see sim/quadrotor/params.py). TH_GAIN_PRESET = 1
flies the seed paper's gains instead (PAPER_GAINS below) and ignores the individual gain parameters;
limits always come from their own parameters. Attitude P gains are PX4's (rate setpoint = 2 * P *
quaternion error): the paper's time constant tau = 0.8 s and yaw weight 0.4 are P = 1 / tau = 1.25
for roll and pitch and 0.4 / tau = 0.5 for yaw. Rate-loop outputs are normalised torques: 1 is the
torque of a unit differential command on every rotor (the course mixer's units).
"""

from autopilot.params.spec import float_param, int_param

GAIN_PRESET_PARAMS = 0
GAIN_PRESET_PAPER = 1

PARAMS = (
    float_param("MPC_XY_P", 1.0, 0.0, 10.0, "1/s", "Horizontal position P gain: velocity setpoint per metre of error"),
    float_param("MPC_Z_P", 1.5, 0.0, 10.0, "1/s", "Vertical position P gain: velocity setpoint per metre of error"),
    float_param(
        "TH_XY_POS_D", 0.1, 0.0, 5.0, "", "Horizontal position D gain: velocity setpoint per m/s of error rate"
    ),
    float_param("TH_Z_POS_D", 0.2, 0.0, 5.0, "", "Vertical position D gain: velocity setpoint per m/s of error rate"),
    float_param("MPC_XY_VEL_P_ACC", 3.0, 0.0, 20.0, "1/s", "Horizontal velocity P gain: m/s^2 per m/s of error"),
    float_param(
        "MPC_XY_VEL_I_ACC", 0.5, 0.0, 20.0, "1/s^2", "Horizontal velocity I gain: m/s^2 per m of integrated error"
    ),
    float_param("MPC_XY_VEL_D_ACC", 0.2, 0.0, 5.0, "", "Horizontal velocity D gain: m/s^2 per m/s^2 of error rate"),
    float_param("MPC_Z_VEL_P_ACC", 4.0, 0.0, 20.0, "1/s", "Vertical velocity P gain: m/s^2 per m/s of error"),
    float_param(
        "MPC_Z_VEL_I_ACC", 1.0, 0.0, 20.0, "1/s^2", "Vertical velocity I gain: m/s^2 per m of integrated error"
    ),
    float_param("MPC_Z_VEL_D_ACC", 0.3, 0.0, 5.0, "", "Vertical velocity D gain: m/s^2 per m/s^2 of error rate"),
    float_param("MPC_XY_VEL_MAX", 12.0, 0.0, 20.0, "m/s", "Maximum horizontal velocity setpoint"),
    float_param("MPC_Z_VEL_MAX_UP", 3.0, 0.5, 8.0, "m/s", "Maximum climb rate setpoint"),
    float_param("MPC_Z_VEL_MAX_DN", 1.5, 0.5, 4.0, "m/s", "Maximum descent rate setpoint"),
    float_param(
        "TH_ACC_MAX", 10.0, 1.0, 30.0, "m/s^2", "Limit of each axis of the velocity loop's acceleration output"
    ),
    float_param(
        "MPC_ACC_HOR_MAX",
        5.0,
        1.0,
        15.0,
        "m/s^2",
        "Limit of the horizontal acceleration the velocity loop asks for (keeps steps within the attitude's reach)",
    ),
    float_param("MPC_TILTMAX_AIR", 45.0, 5.0, 89.0, "deg", "Maximum tilt of the thrust vector in flight"),
    float_param("MPC_THR_MIN", 0.12, 0.0, 0.5, "", "Minimum collective thrust in flight, normalised to full thrust"),
    float_param("MPC_THR_MAX", 1.0, 0.2, 1.0, "", "Maximum collective thrust, normalised to full thrust"),
    float_param("MC_ROLL_P", 3.0, 0.0, 12.0, "1/s", "Roll attitude P gain (1 / time constant)"),
    float_param("MC_PITCH_P", 3.0, 0.0, 12.0, "1/s", "Pitch attitude P gain (1 / time constant)"),
    float_param("MC_YAW_P", 1.0, 0.0, 5.0, "1/s", "Yaw attitude P gain (yaw weight / time constant)"),
    float_param("MC_ROLLRATE_MAX", 220.0, 0.0, 1800.0, "deg/s", "Maximum roll rate setpoint"),
    float_param("MC_PITCHRATE_MAX", 220.0, 0.0, 1800.0, "deg/s", "Maximum pitch rate setpoint"),
    float_param("MC_YAWRATE_MAX", 200.0, 0.0, 1800.0, "deg/s", "Maximum yaw rate setpoint"),
    float_param("MC_ROLLRATE_P", 10.0, 0.0, 50.0, "", "Roll rate P gain: normalised torque per rad/s"),
    float_param("MC_ROLLRATE_I", 0.0, 0.0, 50.0, "", "Roll rate I gain: normalised torque per rad"),
    float_param("MC_ROLLRATE_D", 0.2, 0.0, 5.0, "", "Roll rate D gain: normalised torque per rad/s^2"),
    float_param("MC_PITCHRATE_P", 10.0, 0.0, 50.0, "", "Pitch rate P gain: normalised torque per rad/s"),
    float_param("MC_PITCHRATE_I", 0.0, 0.0, 50.0, "", "Pitch rate I gain: normalised torque per rad"),
    float_param("MC_PITCHRATE_D", 0.2, 0.0, 5.0, "", "Pitch rate D gain: normalised torque per rad/s^2"),
    float_param("MC_YAWRATE_P", 6.0, 0.0, 50.0, "", "Yaw rate P gain: normalised torque per rad/s"),
    float_param("MC_YAWRATE_I", 0.0, 0.0, 50.0, "", "Yaw rate I gain: normalised torque per rad"),
    float_param("MC_YAWRATE_D", 0.1, 0.0, 5.0, "", "Yaw rate D gain: normalised torque per rad/s^2"),
    float_param("MC_RR_INT_LIM", 0.3, 0.0, 1.0, "", "Roll rate integrator limit, normalised torque"),
    float_param("MC_PR_INT_LIM", 0.3, 0.0, 1.0, "", "Pitch rate integrator limit, normalised torque"),
    float_param("MC_YR_INT_LIM", 0.3, 0.0, 1.0, "", "Yaw rate integrator limit, normalised torque"),
    float_param("IMU_DGYRO_CUTOFF", 30.0, 1.0, 1000.0, "Hz", "Low-pass cutoff of the rate loop's derivative term"),
    int_param(
        "TH_GAIN_PRESET", GAIN_PRESET_PARAMS, 0, 1, "", "Gains: 0 = the gain parameters, 1 = the seed paper's gains"
    ),
    float_param("LNDMC_Z_VEL_MAX", 0.25, 0.1, 2.0, "m/s", "Land detector: maximum vertical speed when landed"),
    float_param("LNDMC_XY_VEL_MAX", 1.5, 0.1, 5.0, "m/s", "Land detector: maximum horizontal speed when landed"),
    float_param("LNDMC_ROT_MAX", 20.0, 5.0, 360.0, "deg/s", "Land detector: maximum rotation rate when landed"),
    float_param("LNDMC_TRIG_TIME", 1.0, 0.1, 10.0, "s", "Land detector: time the conditions must hold before landed"),
)

PAPER_GAINS: dict[str, float] = {
    "MPC_XY_P": 0.6, "MPC_Z_P": 0.8, "TH_XY_POS_D": 0.1, "TH_Z_POS_D": 0.2,
    "MPC_XY_VEL_P_ACC": 0.6, "MPC_XY_VEL_I_ACC": 0.1, "MPC_XY_VEL_D_ACC": 0.2,
    "MPC_Z_VEL_P_ACC": 0.8, "MPC_Z_VEL_I_ACC": 0.2, "MPC_Z_VEL_D_ACC": 0.3,
    "MC_ROLL_P": 1.25, "MC_PITCH_P": 1.25, "MC_YAW_P": 0.5,
    "MC_ROLLRATE_P": 6.0, "MC_ROLLRATE_I": 0.0, "MC_ROLLRATE_D": 0.4,
    "MC_PITCHRATE_P": 6.0, "MC_PITCHRATE_I": 0.0, "MC_PITCHRATE_D": 0.4,
    "MC_YAWRATE_P": 6.0, "MC_YAWRATE_I": 0.0, "MC_YAWRATE_D": 0.4,
}
"""The seed paper's gains (TH_GAIN_PRESET = 1): position and velocity PIDs, tau 0.8 s, yaw weight 0.4, rate PID."""
