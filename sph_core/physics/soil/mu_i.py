"""The mu(I) rheology of Jop, Forterre & Pouliquen (2006, Nature 441): not in the seed, a variant
of the soil effect ([effects.soil] model = "mu-i"), the law Lagrée, Staron & Popinet (2011, JFM
686) used for column collapses, beside the seed's Mohr-Coulomb law (eq. 14, mohr_coulomb.py):

    eta = (C + mu(I) max(p, 0)) / |gamma|,  capped at mu_max,
    mu(I) = mu_s + delta_mu / (I_0 / I + 1),  I = d |gamma| / sqrt(max(p, 0) / rho_s),

with |gamma| = sqrt(gamma_ij gamma_ij / 2) = S* / sqrt(2) the second invariant of the strain-rate
tensor gamma_ij = du_i/dx_j + du_j/dx_i, which is the eps of eq. 7 (S* of eq. 9 = sqrt(eps:eps)).
So |tau| = sqrt(tau:tau / 2) = C + mu(I) p where the soil yields. mu_s = tan(Phi), Phi the
material's friction angle; d the grain diameter, rho_s the grains' density. At I -> 0 (slow
shear) mu -> mu_s; at I >> I_0 mu -> mu_s + delta_mu. The cap mu_max regularises S* -> 0 as in
eq. 14. Defaults: delta_mu, I_0 and d of Lagrée et al. (0.28, 0.4, 0.7 mm), rho_s of quartz.
Compared with eq. 14 at the same Phi: eq. 14's yield is sqrt(tau:tau) = p sin(Phi), i.e.
|tau| = p sin(Phi) / sqrt(2) (0.50 p at 45 deg), here |tau| >= p tan(Phi) (1.0 p at 45 deg).
"""
import math
from typing import NamedTuple

import numpy as np
from numba import njit

from sph_core.physics.declare import Param

DELTA_MU = 0.28  # mu_2 - mu_s (Lagrée et al. 2011)
I0 = 0.4  # I_0 (Lagrée et al. 2011)
GRAIN_DIAMETER = 0.7e-3  # d [m] (Lagrée et al. 2011)
GRAIN_DENSITY = 2650.0  # rho_s [kg/m^3], quartz
SQRT2 = math.sqrt(2.0)

PARAMS = (
    Param("delta_mu", DELTA_MU, "1", "mu(I): mu_2 - mu_s, the friction gained at high inertial number", min=0.0,
          variants=("mu-i",)),
    Param("i0", I0, "1", "mu(I): I_0, the inertial number of half the gain", positive=True, variants=("mu-i",)),
    Param("grain_diameter", GRAIN_DIAMETER, "m", "mu(I): grain diameter d", positive=True, variants=("mu-i",)),
    Param("grain_density", GRAIN_DENSITY, "kg/m^3", "mu(I): grain density rho_s", positive=True,
          variants=("mu-i",)),
)


class MuI(NamedTuple):
    is_soil: np.ndarray  # (materials,) bool
    cohesion: np.ndarray  # (materials,) C [Pa]
    mu_s: np.ndarray  # (materials,) tan of the friction angle
    mu_max: np.ndarray  # (materials,) cap [Pa s]
    delta_mu: float
    i0: float
    d_sqrt_rho_s: float  # d sqrt(rho_s) [m kg^0.5 m^-1.5]


def mu_i_for(materials, params: dict) -> MuI:
    soil = np.array([m.friction_angle is not None for m in materials])
    phi = np.radians([m.friction_angle or 0.0 for m in materials])
    return MuI(soil, np.array([m.cohesion for m in materials], dtype=np.float64), np.tan(phi),
               np.array([m.max_viscosity for m in materials], dtype=np.float64), float(params["delta_mu"]),
               float(params["i0"]), float(params["grain_diameter"] * math.sqrt(params["grain_density"])))


@njit(cache=True)
def mu_i_viscosity(cohesion, mu_s, mu_max, delta_mu, i0, d_sqrt_rho_s, p, s_star):
    """eta of the module docstring [Pa s]: mu_max where that is less (and at S* = 0)."""
    gamma = s_star / SQRT2
    p = max(p, 0.0)
    friction = mu_s
    if p > 0.0 and gamma > 0.0:
        inertial = d_sqrt_rho_s * gamma / math.sqrt(p)
        friction += delta_mu * inertial / (i0 + inertial)  # delta_mu / (I_0 / I + 1)
    tau = cohesion + friction * p
    if tau >= mu_max * gamma:
        return mu_max
    return tau / gamma
