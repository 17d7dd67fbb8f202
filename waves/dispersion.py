"""Linear (Airy) dispersion: omega^2 = g k tanh(k h).

Dean & Dalrymple (1991), *Water Wave Mechanics for Engineers and Scientists*, ch. 3-4.
The seed (Ulrich & Rung, sec. 4.2, table 1) states period, wavelength and depth of its waves;
these functions derive one from the other (see NOTES.md item 3).

All functions take scalars or numpy arrays (broadcast together) and return float64 of the
broadcast shape. Periods in s, lengths in m, wavenumbers in 1/m, speeds in m/s.
"""
from __future__ import annotations

import numpy as np

from sph_core.constants import G
from waves._arrays import positive_array, scalar_if_0d

GRAVITY = G  # default gravitational acceleration [m/s^2], used by every function in waves/

_MAX_NEWTON_STEPS = 50
_NEWTON_STEP_TOLERANCE = 1e-14  # relative size of the last Newton step; the next one is then ~1e-28


def solve_kh(omega_sq_h_over_g) -> np.ndarray:
    """kh solving kh tanh(kh) = omega^2 h / g (the dimensionless dispersion relation).

    Initial guess: Fenton & McKee (1990), kh = x / tanh(x^(3/4))^(2/3), within 1.7 %;
    then Newton iterations on f(y) = y tanh y - x until the step is below 1e-14 y.
    """
    x = positive_array("omega^2 h / g", omega_sq_h_over_g)
    y = x / np.tanh(x**0.75) ** (2.0 / 3.0)
    for _ in range(_MAX_NEWTON_STEPS):
        tanh_y = np.tanh(y)
        step = (y * tanh_y - x) / (tanh_y + y * (1.0 - tanh_y**2))
        y = y - step
        if np.all(np.abs(step) <= _NEWTON_STEP_TOLERANCE * y):
            return y
    raise RuntimeError(f"dispersion: Newton iteration did not converge for omega^2 h/g = {x!r}")


def wavenumber_from_period(period, depth, g: float = GRAVITY):
    """Wavenumber k [1/m] of a linear wave of period T [s] in water of depth h [m]."""
    omega = 2.0 * np.pi / positive_array("period", period)
    h = positive_array("depth", depth)
    return scalar_if_0d(solve_kh(omega**2 * h / g) / h)


def wavelength_from_period(period, depth, g: float = GRAVITY):
    """Wavelength L = 2 pi / k [m] for period T [s] and depth h [m]."""
    return scalar_if_0d(2.0 * np.pi / np.asarray(wavenumber_from_period(period, depth, g)))


def period_from_wavelength(wavelength, depth, g: float = GRAVITY):
    """Period T = 2 pi / sqrt(g k tanh(k h)) [s] for wavelength L [m] and depth h [m] (explicit)."""
    k = 2.0 * np.pi / positive_array("wavelength", wavelength)
    h = positive_array("depth", depth)
    return scalar_if_0d(2.0 * np.pi / np.sqrt(g * k * np.tanh(k * h)))


def deep_water_wavelength(period, g: float = GRAVITY):
    """L0 = g T^2 / (2 pi) [m], the limit of L for h -> infinity and an upper bound at any depth."""
    return scalar_if_0d(g * positive_array("period", period) ** 2 / (2.0 * np.pi))


def depth_fitting(period, wavelength, g: float = GRAVITY):
    """Depth h [m] at which period and wavelength satisfy the dispersion relation.

    h = atanh(omega^2 / (g k)) / k; NaN where L >= L0 (no depth fits).
    """
    omega = 2.0 * np.pi / positive_array("period", period)
    k = 2.0 * np.pi / positive_array("wavelength", wavelength)
    ratio = omega**2 / (g * k)
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.where(ratio < 1.0, np.arctanh(np.minimum(ratio, 1.0)) / k, np.nan)
    return scalar_if_0d(h)


def group_velocity_ratio(kh):
    """n = c_g / c = (1 + 2kh / sinh 2kh) / 2; 1 in shallow water, 1/2 in deep water.

    2kh/sinh 2kh is evaluated as 4kh e^(-2kh) / (1 - e^(-4kh)), which neither overflows nor
    loses digits for small kh.
    """
    y = positive_array("kh", kh)
    ratio = 4.0 * y * np.exp(-2.0 * y) / -np.expm1(-4.0 * y)
    return scalar_if_0d(0.5 * (1.0 + ratio))


def phase_velocity(period, depth, g: float = GRAVITY):
    """Phase speed c = L / T [m/s]."""
    return scalar_if_0d(np.asarray(wavelength_from_period(period, depth, g)) / np.asarray(period, dtype=float))


def group_velocity(period, depth, g: float = GRAVITY):
    """Group velocity c_g = n c [m/s] (energy propagation speed)."""
    k = np.asarray(wavenumber_from_period(period, depth, g))
    n = group_velocity_ratio(k * np.asarray(depth, dtype=float))
    return scalar_if_0d(n * np.asarray(phase_velocity(period, depth, g)))
