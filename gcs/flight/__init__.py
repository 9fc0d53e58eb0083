"""The flight: connect, upload, arm, take off, fly the mission or offboard stream, watch, land; the run's summary."""
