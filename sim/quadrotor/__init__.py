"""The simulated quadrotor: typed vehicle presets, rigid-body dynamics, rotors, ground contact and crashes.

    from sim.quadrotor import load_vehicle, QuadrotorSim, PHYSICS_RATE_HZ
    sim = QuadrotorSim(load_vehicle("tello"), world, spawn_ned_m=(0.0, 0.0, -0.25))
    sim.step((0.5, 0.5, 0.5, 0.5), 1.0 / PHYSICS_RATE_HZ)
"""

from sim.quadrotor.battery import BatteryPack, BatterySpec, PackState
from sim.quadrotor.contact import MAX_TOUCHDOWN_SPEED_MPS
from sim.quadrotor.params import DEFAULT_PRESET, VehicleParams, load_vehicle, preset_names
from sim.quadrotor.simulator import PHYSICS_DT_US, PHYSICS_RATE_HZ, CrashEvent, QuadrotorSim, QuadState

__all__ = [
    "DEFAULT_PRESET",
    "MAX_TOUCHDOWN_SPEED_MPS",
    "PHYSICS_DT_US",
    "PHYSICS_RATE_HZ",
    "BatteryPack",
    "BatterySpec",
    "CrashEvent",
    "PackState",
    "QuadState",
    "QuadrotorSim",
    "VehicleParams",
    "load_vehicle",
    "preset_names",
]
