"""Sweeps: every combination of a config's maps, seeds, wind, speeds, modes and planner settings, each
flight in-process (the gcs's flight procedure against the autopilot's own vehicle, lockstep, no sockets).

This package is the one composition root that holds both sides in one process: `gcs` and `autopilot`
never import each other (DESIGN.md), and neither imports this package. See docs/architecture.md, "Sweeps".
"""
