"""Wind: a steady wind from a direction plus first-order Gauss-Markov turbulence with a correlation length.

Steady part, as ArduPilot's SITL: SIM_WIND_SPD (m/s), SIM_WIND_DIR (deg, the direction the
wind comes FROM, clockwise from north) and SIM_WIND_DIR_Z (deg, 0 horizontal, 90 a pure
updraft). The air mass moves the other way: from 270 (west) the air moves east.

Turbulence: each NED axis is a first-order Gauss-Markov process
    g <- a g + sigma sqrt(1 - a^2) n,   a = exp(-dt / tau),   tau = L / V,
with n unit white Gaussian noise, so g has mean 0, standard deviation sigma and
autocorrelation exp(-|lag| / tau) at every step length. This is the Dryden model's
longitudinal (u) shaping filter, sampled exactly (MIL-F-8785C, H_u(s) = sigma_u sqrt(2 L_u /
(pi V)) / (1 + (L_u / V) s)), used on all three axes. Why not the full Dryden set: its
lateral and vertical filters are second order and its scale lengths and the time constant
L / V assume a vehicle flying through frozen turbulence at airspeed V, which a hovering
multicopter is not; one first-order filter per axis keeps the statistics exact and testable,
and keeps SIM_WIND_TURB's ArduPilot meaning (the gusts' standard deviation in m/s; ArduPilot
filters Gaussian noise to a std of about SIM_WIND_TURB). The frozen field is carried past the
vehicle by the mean wind: V = max(SIM_WIND_SPD, MIN_ADVECTION_MPS), so gusts change faster in
a stronger wind, as in Dryden. The vertical gust is VERTICAL_SIGMA_RATIO of the horizontal
one (Dryden's sigma_w / sigma_u at 10 m height) over its own length VERTICAL_LENGTH_RATIO of
L (Dryden's L_w / L_u there), since gusts near the ground are mostly horizontal.

Pure: no clock, no sockets; noise comes from the injected numpy Generator (drawn in blocks,
so the same seed and the same sequence of calls give the same gusts).
"""

from __future__ import annotations

import math

import numpy as np

from sim.noise import normal_rows
from sim.vec3 import Vec3

WIND_MAX_MPS = 50.0
TURB_MAX_MPS = 10.0
DEFAULT_TURB_LENGTH_M = 20.0
"""Between Dryden's L_w (= h) and L_u (about 40 m at 5 m height): treehop flies 1-10 m above the ground."""
MIN_ADVECTION_MPS = 1.0
"""The speed that carries the turbulence past a vehicle in calm air (tau = L / V must stay finite)."""
VERTICAL_SIGMA_RATIO = 0.53
VERTICAL_LENGTH_RATIO = 0.15
_BLOCK = 1024


def steady_wind_ned_mps(speed_mps: float, from_deg: float, dir_z_deg: float = 0.0) -> Vec3:
    """The air mass's velocity (NED m/s) of a wind of speed_mps from from_deg, dir_z_deg above horizontal."""
    _check_speed(speed_mps)
    _check_finite("wind direction", from_deg)
    _check_finite("wind vertical direction", dir_z_deg)
    if not -90.0 <= dir_z_deg <= 90.0:
        raise ValueError(f"wind vertical direction must be in [-90, 90] deg, got {dir_z_deg}")
    d, z = math.radians(from_deg), math.radians(dir_z_deg)
    horizontal = speed_mps * math.cos(z)
    return (-horizontal * math.cos(d), -horizontal * math.sin(d), -speed_mps * math.sin(z))


class Wind:
    """Steady wind plus turbulence; call update(dt_s) each physics step, then read velocity_ned_mps."""

    def __init__(self, rng: np.random.Generator) -> None:
        self._speed_mps = 0.0
        self._steady: Vec3 = (0.0, 0.0, 0.0)
        self._sigma_mps = 0.0
        self._length_m = DEFAULT_TURB_LENGTH_M
        self._noise = normal_rows(rng, 3, _BLOCK)
        self._coefficients_key: tuple[float, ...] = ()
        self._coefficients = (0.0, 0.0, 0.0, 0.0)
        self.reset()

    @property
    def steady_ned_mps(self) -> Vec3:
        return self._steady

    @property
    def gust_ned_mps(self) -> Vec3:
        return self._gust

    @property
    def velocity_ned_mps(self) -> Vec3:
        """The air mass's velocity now: steady plus gust (NED m/s)."""
        s, g = self._steady, self._gust
        return (s[0] + g[0], s[1] + g[1], s[2] + g[2])

    @property
    def sigma_mps(self) -> float:
        return self._sigma_mps

    @property
    def time_constant_s(self) -> float:
        """The horizontal gusts' correlation time L / V."""
        return self._length_m / max(self._speed_mps, MIN_ADVECTION_MPS)

    def set_steady(self, speed_mps: float, from_deg: float, dir_z_deg: float = 0.0) -> None:
        """SIM_WIND_SPD, SIM_WIND_DIR, SIM_WIND_DIR_Z; ValueError (nothing changed) if out of range."""
        self._steady = steady_wind_ned_mps(speed_mps, from_deg, dir_z_deg)
        self._speed_mps = float(speed_mps)

    def set_turbulence(self, sigma_mps: float, length_m: float = DEFAULT_TURB_LENGTH_M) -> None:
        """SIM_WIND_TURB (gust std, m/s, 0 off) and the correlation length (m); ValueError if out of range."""
        _check_finite("turbulence", sigma_mps)
        if not 0.0 <= sigma_mps <= TURB_MAX_MPS:
            raise ValueError(f"turbulence must be in [0, {TURB_MAX_MPS:g}] m/s, got {sigma_mps}")
        _check_finite("turbulence correlation length", length_m)
        if not length_m > 0.0:
            raise ValueError(f"turbulence correlation length must be positive, got {length_m} m")
        self._sigma_mps = float(sigma_mps)
        self._length_m = float(length_m)

    def reset(self) -> None:
        """Calm gusts (the steady wind and the settings stay)."""
        self._gust: Vec3 = (0.0, 0.0, 0.0)

    def update(self, dt_s: float) -> None:
        """Advance the gusts by dt_s seconds."""
        if not dt_s > 0.0:
            raise ValueError(f"wind step must be positive, got dt_s = {dt_s}")
        if self._sigma_mps == 0.0:
            self._gust = (0.0, 0.0, 0.0)
            return
        n = next(self._noise)
        key = (dt_s, self._sigma_mps, self._length_m, self._speed_mps)
        if key != self._coefficients_key:
            self._coefficients_key, self._coefficients = key, self._filter_coefficients(dt_s)
        a_h, s_h, a_v, s_v = self._coefficients
        g = self._gust
        self._gust = (a_h * g[0] + s_h * n[0], a_h * g[1] + s_h * n[1], a_v * g[2] + s_v * n[2])

    def _filter_coefficients(self, dt_s: float) -> tuple[float, float, float, float]:
        """a and the noise gain sigma sqrt(1 - a^2), horizontal then vertical."""
        tau = self.time_constant_s
        a_h = math.exp(-dt_s / tau)
        a_v = math.exp(-dt_s / (tau * VERTICAL_LENGTH_RATIO))
        return (a_h, self._sigma_mps * math.sqrt(1.0 - a_h * a_h), a_v,
                self._sigma_mps * VERTICAL_SIGMA_RATIO * math.sqrt(1.0 - a_v * a_v))


def _check_speed(speed_mps: float) -> None:
    _check_finite("wind speed", speed_mps)
    if not 0.0 <= speed_mps <= WIND_MAX_MPS:
        raise ValueError(f"wind speed must be in [0, {WIND_MAX_MPS:g}] m/s, got {speed_mps}")


def _check_finite(what: str, value: float) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
