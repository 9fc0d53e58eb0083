"""Parameters of the vehicle's health: the battery's warning levels (PX4 lib/battery) and the failure
detector's attitude limits (PX4 failure_detector, the older roll/pitch form), PX4's names, defaults
and ranges.

The battery warns LOW below BAT_LOW_THR of its charge, CRITICAL below BAT_CRIT_THR and EMERGENCY
below BAT_EMERGEN_THR (fractions). The failure detector reports an attitude failure when the roll
stays beyond FD_FAIL_R (or the pitch beyond FD_FAIL_P) for FD_FAIL_R_TTRI (FD_FAIL_P_TTRI)
seconds while armed; 0 degrees turns that axis's check off.
"""

from autopilot.params.spec import float_param

PARAMS = (
    float_param("BAT_LOW_THR", 0.15, 0.12, 0.5, "", "Low battery threshold (fraction of the charge)"),
    float_param("BAT_CRIT_THR", 0.07, 0.05, 0.25, "", "Critical battery threshold (fraction of the charge)"),
    float_param("BAT_EMERGEN_THR", 0.05, 0.03, 0.1, "", "Emergency battery threshold (fraction of the charge)"),
    float_param("FD_FAIL_R", 60.0, 0.0, 180.0, "deg", "Failure detector: maximum roll (0 = off)"),
    float_param("FD_FAIL_P", 60.0, 0.0, 180.0, "deg", "Failure detector: maximum pitch (0 = off)"),
    float_param("FD_FAIL_R_TTRI", 0.3, 0.02, 5.0, "s", "Failure detector: time beyond FD_FAIL_R to trigger"),
    float_param("FD_FAIL_P_TTRI", 0.3, 0.02, 5.0, "s", "Failure detector: time beyond FD_FAIL_P to trigger"),
)
