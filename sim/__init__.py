"""treehop's bottom layer: the world map, geometry, frames, geodesy, quadrotor dynamics and clocks.

numpy and scipy only; imports nothing from `autopilot` or `gcs`.
"""
