"""Mission and path-reference parameters (PX4 names and meanings; defaults sized for treehop's small, cluttered maps).

MIS_TAKEOFF_ALT, MPC_XY_CRUISE, MPC_TKO_SPEED, MPC_LAND_SPEED and COM_OF_LOSS_T, which the
mission and offboard pieces also read, are in the commander's table.
"""

from autopilot.params.spec import float_param

PARAMS = (
    float_param(
        "NAV_ACC_RAD",
        1.0,
        0.05,
        200.0,
        "m",
        "Acceptance radius of a waypoint whose item leaves it at 0 (PX4 defaults to 10 m; treehop's maps are small)",
    ),
    float_param("NAV_MC_ALT_RAD", 0.3, 0.05, 10.0, "m", "Vertical acceptance radius of a takeoff item"),
    float_param(
        "MPC_ACC_HOR",
        1.0,
        0.3,
        15.0,
        "m/s^2",
        "Most path acceleration any navigator mode asks for to change speed or stop",
    ),
    float_param(
        "MPC_XY_ERR_MAX",
        1.0,
        0.1,
        10.0,
        "m",
        "Tracking error beyond which the mission reference slows down, and is held at twice this",
    ),
)
