"""Simulated sensors: IMU, barometer, heading source and GPS, with figures from the vehicle preset.

    from sim.sensors import SensorSuite
    sensors = SensorSuite(vehicle.sensors, vehicle.gravity_mps2, np.random.default_rng(seed), noise_scale=1.0)
    imu = sensors.update(sim.state)       # every physics step: an ImuSample every sensors.imu_dt_s, else None
    sensors.baro, sensors.heading, sensors.gps      # a new sample this step, or None
    sensors.receiver.enabled = False                # a GPS outage
    sensors.set_fault("gps", Fault.OFF)             # an injected failure: OFF, STUCK (GPS also WRONG), OK
"""

from sim.sensors.baro import BaroSample
from sim.sensors.fault import Fault
from sim.sensors.gps import FIX_TYPE_3D, FIX_TYPE_NO_FIX, GpsSample
from sim.sensors.heading import HeadingSample
from sim.sensors.imu import ImuSample
from sim.sensors.spec import IDEAL_SENSORS, BaroSpec, GpsSpec, HeadingSpec, ImuSpec, SensorSpecs
from sim.sensors.suite import FAULTY_SENSORS, IMU_RATE_HZ, SensorSuite

__all__ = [
    "FAULTY_SENSORS",
    "FIX_TYPE_3D",
    "FIX_TYPE_NO_FIX",
    "IDEAL_SENSORS",
    "IMU_RATE_HZ",
    "BaroSample",
    "Fault",
    "BaroSpec",
    "GpsSample",
    "GpsSpec",
    "HeadingSample",
    "HeadingSpec",
    "ImuSample",
    "ImuSpec",
    "SensorSpecs",
    "SensorSuite",
]
