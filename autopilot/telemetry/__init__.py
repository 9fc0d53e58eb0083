"""Telemetry: PX4-rate streams per link, message builders, SYS_STATUS health bits, a simulated battery."""
