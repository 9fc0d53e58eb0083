"""Failure injection (MAV_CMD_INJECT_FAILURE, `--fail`) and the failure detector, as PX4's (pure)."""
