"""Density diffusion (delta-SPH) in the continuity equation; not in the seed.

Weakly compressible SPH with eq. 2 alone lets density noise grow in long, wavy runs (seen in
the wave tank: peak accelerations doubling about every second until the run fails). The
standard remedy adds a diffusive term to eq. 2 (Molteni & Colagrossi 2009), here with the
hydrostatic correction of Fourtakas et al. (2019), as DualSPHysics does:

    drho_i/dt += delta h_s c sum_j psi_ij . grad_i W_ij V_j,
    psi_ij = 2 (rho_ji - rho_ji^H) r_ji / |r_ij|^2,
    rho_ji^H = rho0 [(1 + rho0 g . r_ji / p0)^(1/gamma) - 1] ~ rho0 g . r_ji / c^2
               (the Tait density of the hydrostatic pressure difference between j and i,
               linearised: rho0 |g| h / p0 < 1e-2, so the error is below 1e-4 of a tiny term;
               0 without gravity),

h_s = h / 2 the smoothing length (h the support radius), c the speed of sound, V_j = m_j / rho_j,
delta = 0.1 by default. Only between movable particles of one material: walls and the density
jump between water and soil take no part, so the term conserves each material's mass.
"""
from typing import NamedTuple

import numpy as np

DELTA = 0.1  # delta of the diffusive term [-]


class DensityDiffusion(NamedTuple):
    coef: float  # 2 delta h_s c [m^2/s]
    gx: float  # gravity [m/s^2]
    gy: float
    gz: float
    rho0_c2: np.ndarray  # (materials,) rho0 / c^2 [kg s^2/m^5]


def density_diffusion_for(delta: float, h: float, eos, gravity) -> DensityDiffusion:
    g = tuple(gravity) if gravity is not None else (0.0, 0.0, 0.0)
    return DensityDiffusion(2.0 * delta * 0.5 * h * eos.c, *g, eos.rho0 / eos.c ** 2)
