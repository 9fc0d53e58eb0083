"""The ground station's MAVLink connection and the pure mission transfer clients."""
