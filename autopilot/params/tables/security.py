"""Parameters of who may control the vehicle: message signing and the ground station's system id.

MAV_SIGN_CFG is PX4's (up to v1.17) with its values; MAV_GCS_SYSID is ArduPilot's name (4.7, formerly
SYSID_MYGCS) for a check PX4 leaves to signing, with PX4's behaviour, any sender, as the default 0.
"""

from autopilot.params.spec import int_param

ANY_GCS = 0

PARAMS = (
    int_param("MAV_SIGN_CFG", 1, 0, 2, "",
              "Signing required: 0 never, 1 on every link but the API link once a key is set, 2 on every link"),
    int_param("MAV_GCS_SYSID", ANY_GCS, 0, 255, "",
              "The ground station's system id: only it may command, write parameters and missions (0 = any)"),
)
