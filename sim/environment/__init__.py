"""The air around the vehicle: steady wind plus seeded turbulence (ArduPilot SIM_WIND_* meanings).

    from sim.environment import Wind
    wind = Wind(np.random.default_rng(seed))
    wind.set_steady(speed_mps=3.0, from_deg=270.0)   # from the west: the air moves east
    wind.set_turbulence(sigma_mps=1.0)
    wind.update(dt_s) ; sim.set_wind(wind.velocity_ned_mps)
    parse_wind("3,270,0.5") -> WindSetting(speed_mps, from_deg, turbulence_mps)   # --wind; UserError if bad
"""

from sim.environment.setting import WindSetting, parse_wind
from sim.environment.wind import DEFAULT_TURB_LENGTH_M, TURB_MAX_MPS, WIND_MAX_MPS, Wind, steady_wind_ned_mps

__all__ = ["DEFAULT_TURB_LENGTH_M", "TURB_MAX_MPS", "WIND_MAX_MPS", "Wind", "WindSetting", "parse_wind",
           "steady_wind_ned_mps"]
