"""treehop's simulated PX4-style flight controller: control, commander, mission, parameters, MAVLink."""
