"""Parameters of the failsafes: what the commander does when the link, the offboard stream, the battery,
the position estimate or the attitude fails, or the vehicle reaches its geofence.

Names, defaults, units, ranges and values are PX4's (commander_params, geofence_params,
failure_detector_params). Enumerated values the table names are the only ones PX4 gives a meaning;
NAV_DLL_ACT 4 is unused in PX4 and treehop treats it, as PX4 does, as no action.
"""

from autopilot.params.spec import float_param, int_param

CBRK_FLIGHTTERM_KEY = 121212
"""PX4's circuit-breaker value: while CBRK_FLIGHTTERM holds it, flight termination is disabled."""

PARAMS = (
    float_param("COM_DL_LOSS_T", 10.0, 5.0, 300.0, "s",
                "Data link loss: time without a GCS heartbeat before NAV_DLL_ACT"),
    int_param("NAV_DLL_ACT", 0, 0, 6, "",
              "Data link loss action: 0 disabled, 1 hold, 2 return, 3 land, 5 terminate, 6 disarm"),
    int_param("COM_DLL_EXCEPT", 0, 0, 7, "",
              "Modes in which data link loss is ignored (bitmask, PX4 v1.14): 1 Mission, 2 Hold, 4 Offboard"),
    int_param("COM_OBL_RC_ACT", 0, 0, 7, "",
              "Offboard loss action: 0 position, 1 altitude, 2 stabilized (each holds: no sticks), 3 return, "
              "4 land, 5 hold, 6 terminate, 7 disarm"),
    int_param("COM_LOW_BAT_ACT", 0, 0, 3, "",
              "Battery failsafe: 0 warning, 1 return, 2 land, 3 return at critical then land at emergency"),
    float_param("COM_ARM_BAT_MIN", -1.0, -1.0, 0.9, "",
                "Least battery charge to arm (fraction); below 0: arming needs a warning below critical"),
    float_param("COM_FAIL_ACT_T", 5.0, 0.0, 25.0, "s",
                "Hold this long before a return, land or descend failsafe (0: at once)"),
    int_param("COM_POS_FS_ACT", 0, 0, 1, "",
              "Position loss with the height still known: 0 descend, 1 terminate"),
    float_param("COM_SPOOLUP_TIME", 1.0, 0.0, 30.0, "s", "Time from arming to motion (failures within it disarm)"),
    int_param("CBRK_FLIGHTTERM", CBRK_FLIGHTTERM_KEY, 0, CBRK_FLIGHTTERM_KEY, "",
              "Flight termination circuit breaker: 121212 disables termination (then a failure only warns)"),
    int_param("GF_ACTION", 2, 0, 5, "",
              "Geofence breach action: 0 none, 1 warning, 2 hold, 3 return, 4 terminate, 5 land"),
    float_param("GF_MAX_HOR_DIST", 0.0, 0.0, 10_000.0, "m", "Largest horizontal distance from home (0: no limit)"),
    float_param("GF_MAX_VER_DIST", 0.0, 0.0, 10_000.0, "m", "Largest height above home (0: no limit)"),
    int_param("GF_PREDICT", 1, 0, 1, "",
              "Trigger the geofence where the vehicle would stop, so it brakes before the fence: 0 off, 1 on"),
)
