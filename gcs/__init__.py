"""treehop's ground station: planning, trajectory, mission files, upload and flight over MAVLink."""
