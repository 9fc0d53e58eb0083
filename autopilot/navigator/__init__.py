"""The navigator and its modes (takeoff, land, loiter, rtl, reposition, mission, offboard), on one path reference."""
