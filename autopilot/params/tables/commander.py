"""Parameters of the commander, its navigator modes and the MAVLink identity.

Names and defaults are PX4's where PX4 has the same quantity (mavlink-interface section 6.4).
MPC_XY_CRUISE defaults lower than PX4's 5 m/s because returns and repositions thread between
obstacles at that speed; RTL_RETURN_ALT is capped by the map's ceiling when it is used.
A hold, land, return or reposition entered at speed first brakes to its stopping point at
TH_BRAKE_ACC (or MPC_ACC_HOR if larger) with the jerk limit MPC_JERK_AUTO: about 1 m from 2 m/s
and 2 m from 3 m/s with the defaults, a stop the tello tracks within a quarter of a metre.
"""

from autopilot.params.spec import float_param, int_param

PARAMS = (
    float_param("COM_DISARM_LAND", 2.0, 0.0, 20.0, "s", "Auto-disarm this long after landing (0 = never)"),
    float_param(
        "COM_DISARM_PRFLT", 10.0, 0.0, 60.0, "s", "Auto-disarm this long after arming without takeoff (0 = never)"
    ),
    float_param("COM_OF_LOSS_T", 1.0, 0.0, 60.0, "s", "Offboard setpoint stream loss timeout"),
    float_param("MIS_TAKEOFF_ALT", 2.5, 0.3, 100.0, "m", "Takeoff height above home"),
    float_param("MPC_TKO_SPEED", 1.5, 0.2, 5.0, "m/s", "Takeoff climb speed"),
    float_param("MPC_LAND_SPEED", 0.7, 0.2, 3.0, "m/s", "Landing descent speed"),
    float_param("MPC_XY_CRUISE", 3.0, 0.5, 12.0, "m/s", "Horizontal speed of returns and repositions"),
    float_param(
        "TH_BRAKE_ACC",
        3.0,
        0.5,
        10.0,
        "m/s^2",
        "Deceleration of the stop when a hold, land, return or reposition starts at speed",
    ),
    float_param("MPC_JERK_AUTO", 8.0, 1.0, 80.0, "m/s^3", "Jerk limit of that stop"),
    float_param("MC_ORBIT_RAD_MAX", 1000.0, 1.0, 10_000.0, "m", "Largest radius of an Orbit (MAV_CMD_DO_ORBIT)"),
    float_param("MPC_YAWRAUTO_MAX", 45.0, 0.0, 360.0, "deg/s", "Yaw rate limit of the automatic heading (Orbit)"),
    int_param("SYS_FAILURE_EN", 0, 0, 1, "", "Enable failure injection (MAV_CMD_INJECT_FAILURE): 0 off, 1 on"),
    float_param("RTL_RETURN_ALT", 60.0, 0.0, 500.0, "m", "Return height above home when there is no breadcrumb trail"),
    int_param("MAV_SYS_ID", 1, 1, 250, "", "MAVLink system id (set from --instance at start)"),
)
