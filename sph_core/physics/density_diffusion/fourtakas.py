"""Density diffusion (delta-SPH) in the continuity equation; not in the seed.

Eq. 2 alone lets density noise grow in long wavy runs; the standard remedy (Molteni &
Colagrossi 2009) adds a diffusive term, here with the hydrostatic correction of Fourtakas et
al. (2019), as DualSPHysics does:

    drho_i/dt += delta h_s c sum_j psi_ij . grad_i W_ij V_j,
    psi_ij = 2 (rho_ji - rho_ji^H) r_ji / |r_ij|^2,   rho_ji^H ~ rho0 g . r_ji / c^2,

h_s = h / 2, c the speed of sound, V_j = m_j / rho_j, delta = 0.1 by default. Only between
movable particles of one material, so each material's mass is conserved (docs/physics.md).
"""
from typing import NamedTuple

import numpy as np
from sph_core.physics.declare import Effect, Param, term, variant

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


@term(off=lambda diff, dd, parts, i, j, rx, ry, rz, f, three_d: dd)
def diffusion_pair(diff, dd, parts, i, j, rx, ry, rz, f, three_d):
    """The diffusive sum dd with neighbour j added; f = (dW/dr) / r."""


@variant(diffusion_pair, DensityDiffusion)
def _diffusion_pair(diff, dd, parts, i, j, rx, ry, rz, f, three_d):
    mat, rho = parts.mat, parts.rho
    if parts.movable[i] and parts.movable[j] and mat[j] == mat[i]:
        rho_h = -diff.rho0_c2[mat[i]] * (diff.gx * rx + diff.gy * ry)
        if three_d is not None:
            rho_h -= diff.rho0_c2[mat[i]] * diff.gz * rz
        dd -= (rho[j] - rho[i] - rho_h) * f * parts.mass[j] / rho[j]
    return dd


@term(off=lambda diff, dd: 0.0)
def diffusion_rate(diff, dd):
    """The term's share of drho_i/dt."""


@variant(diffusion_rate, DensityDiffusion)
def _diffusion_rate(diff, dd):
    return diff.coef * dd


EFFECT = Effect(
    "density_diffusion", "delta-SPH density diffusion with the hydrostatic correction (Fourtakas et al. 2019)",
    lambda setup, e: density_diffusion_for(e["delta"], setup.h, setup.eos, setup.gravity),
    params=(Param("delta", DELTA, "1", "delta of the diffusive term", min=0.0, max=1.0,
                    why="delta-SPH uses ~ 0.1"),), seed="not in the seed")
