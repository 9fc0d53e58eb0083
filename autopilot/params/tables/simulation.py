"""Parameters of the simulated world: wind (ArduPilot SITL's SIM_WIND_* names and meanings) and sensor noise.

SIM_WIND_DIR is where the wind comes FROM (deg, clockwise from north; ArduPilot's default 180);
SIM_WIND_DIR_Z tilts it (90 = a pure updraft); SIM_WIND_TURB is the gusts' standard deviation
(m/s) and TH_WIND_TURB_L their correlation length (sim/environment/wind.py: first-order
Gauss-Markov gusts, time constant L / max(SIM_WIND_SPD, 1 m/s)). The wind is off by default,
as in ArduPilot. TH_SENS_NOISE scales every sensor noise and bias figure of the vehicle preset:
1 the preset's figures (the default, as PX4 SITL's sensors are noisy), 0 noise-free sensors
that read the truth exactly, for bit-exact tests. SIM_BAT_DRAIN (PX4's name: the seconds a full
pack lasts) speeds the battery's discharge up so that a hover would empty it in that time (the
current drawn is unchanged; 0, treehop's default, is the pack's own capacity: PX4 SITL's 60 s is
for its linear drain, not a current model); SIM_BAT_MIN_PCT is the floor the charge never drops
below (PX4's name; 0 here by default, as a real pack has none: PX4 SITL's 50 keeps its drain
from ever warning).
"""

from autopilot.params.spec import float_param
from sim.environment import DEFAULT_TURB_LENGTH_M, TURB_MAX_MPS, WIND_MAX_MPS

SENSOR_NOISE_SCALE_MAX = 10.0

PARAMS = (
    float_param("SIM_WIND_SPD", 0.0, 0.0, WIND_MAX_MPS, "m/s", "Simulated mean wind speed"),
    float_param("SIM_WIND_DIR", 180.0, 0.0, 360.0, "deg", "Simulated wind direction: where it comes from, true"),
    float_param("SIM_WIND_DIR_Z", 0.0, -90.0, 90.0, "deg", "Simulated wind vertical angle: 0 horizontal, 90 updraft"),
    float_param("SIM_WIND_TURB", 0.0, 0.0, TURB_MAX_MPS, "m/s", "Simulated turbulence: the gusts' standard deviation"),
    float_param("TH_WIND_TURB_L", DEFAULT_TURB_LENGTH_M, 1.0, 1000.0, "m", "Simulated turbulence correlation length"),
    float_param("TH_SENS_NOISE", 1.0, 0.0, SENSOR_NOISE_SCALE_MAX, "",
                "Simulated sensor noise scale: 1 the vehicle preset's figures, 0 noise-free (truth-exact)"),
    float_param("SIM_BAT_DRAIN", 0.0, 0.0, 86_400.0, "s",
                "Simulated battery drain: a hover empties the pack in this time (0 = the pack's own capacity)"),
    float_param("SIM_BAT_MIN_PCT", 0.0, 0.0, 100.0, "%", "Simulated battery minimal percentage"),
)
