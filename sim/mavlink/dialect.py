"""The MAVLink 2 common dialect: message classes and message ids (the one place sim imports pymavlink).

pymavlink reads MAVLINK20 when its connection module loads; it is set here too, so importing the
vocabulary first is enough for any entry point.
"""

import os

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

MAVLinkMessage = mavlink.MAVLink_message

__all__ = ["MAVLinkMessage", "mavlink"]
