"""The cascaded multicopter controller as pure libraries, in PX4's split.

position (P + D -> velocity setpoint), velocity (PID -> acceleration setpoint, with the
tilt and thrust limits), thrust_attitude (acceleration + yaw -> collective thrust and
attitude quaternion), attitude (quaternion error -> body rates), rate (PID -> normalised
torque), allocation (mixer with desaturation). Each stage has setters for its gains and
limits, `update(...)` and `reset()`; autopilot/flight_control.py wires them.
"""
