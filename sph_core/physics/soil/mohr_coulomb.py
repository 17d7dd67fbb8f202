"""The soil effect and its seed law, the Mohr-Coulomb soil viscosity of eq. 14: a granular
material as a fluid whose viscosity makes its shear stress equal the Mohr-Coulomb yield stress,

mu = (C + p sin Phi) / S*,  capped at mu_max,
C the cohesion [Pa], Phi the internal friction angle, S* = sqrt(eps : eps) (eq. 9).
NOTES.md item 7: the yield stress uses max(p, 0), so it never goes negative, and S* -> 0
(soil at rest, where eq. 14 is singular) is guarded by the cap without dividing.
The seed takes mu_max = 5000 Pa s for the Louvain bed and 12 kPa s for the sand column.
"""
from typing import NamedTuple

import numpy as np
from numba import njit

from sph_core.physics.declare import Effect, Param, Variant, term, variant
from sph_core.physics.soil.mu_i import PARAMS as MU_I_PARAMS
from sph_core.physics.soil.mu_i import MuI, mu_i_for, mu_i_viscosity
from sph_core.schema import SceneError

MU_MAX = 5000.0  # default cap mu_max of eq. 14 [Pa s] (seed sec. 2.4)
COHESION = 0.0  # default cohesion C [Pa]: cohesionless


class MohrCoulomb(NamedTuple):
    is_soil: np.ndarray  # (materials,) bool, True where eq. 14 replaces mu
    cohesion: np.ndarray  # (materials,) C [Pa]
    sin_phi: np.ndarray  # (materials,) sin of the friction angle
    mu_max: np.ndarray  # (materials,) cap [Pa s]


def mohr_coulomb_for(materials) -> MohrCoulomb:
    """The record for scene materials; a material with a friction angle is soil."""
    soil = np.array([m.friction_angle is not None for m in materials])
    phi = np.radians([m.friction_angle or 0.0 for m in materials])
    return MohrCoulomb(soil, np.array([m.cohesion for m in materials], dtype=np.float64),
                       np.sin(phi), np.array([m.max_viscosity for m in materials], dtype=np.float64))


@njit(cache=True)
def yield_viscosity(cohesion, sin_phi, mu_max, p, s_star):
    """Eq. 14: (C + max(p, 0) sin Phi) / S*, at most mu_max [Pa s] (mu_max at S* = 0)."""
    tau_y = cohesion + max(p, 0.0) * sin_phi
    if tau_y >= mu_max * s_star:
        return mu_max
    return tau_y / s_star


@term(off=lambda law, mat, p, s_star: 0.0)
def soil_viscosity(law, mat, p, s_star):
    """The soil law's viscosity for a particle of soil material mat at pressure p and strain
    magnitude S* (eq. 14, or mu_i.py's mu(I)) [Pa s]."""


@variant(soil_viscosity, MohrCoulomb)
def _mohr_coulomb_viscosity(law, mat, p, s_star):
    return yield_viscosity(law.cohesion[mat], law.sin_phi[mat], law.mu_max[mat], p, s_star)


@variant(soil_viscosity, MuI)
def _mu_i_viscosity(law, mat, p, s_star):
    return mu_i_viscosity(law.cohesion[mat], law.mu_s[mat], law.mu_max[mat], law.delta_mu, law.i0,
                          law.d_sqrt_rho_s, p, s_star)


@term(off=lambda soil, mat, p, s_star, mu: mu)
def soil_or(soil, mat, p, s_star, mu):
    """The soil law's viscosity for a soil material when the soil model is on, else mu [Pa s]."""


def _soil_or(soil, mat, p, s_star, mu):
    if soil.is_soil[mat]:
        return soil_viscosity(soil, mat, p, s_star)
    return mu


for _law in (MohrCoulomb, MuI):
    variant(soil_or, _law)(_soil_or)


def _check(parsed, table, materials, source):
    if not any(m.is_soil for m in materials):
        raise SceneError(f"{source}: effects.soil: no soil material (give a [[materials]] table a friction_angle)")


EFFECT = Effect(
    "soil", "soil materials (those with a friction_angle) take the Mohr-Coulomb viscosity (eq. 14) or mu(I)", None,
    params=(Param("model", "mohr-coulomb", "", "soil law", kind="choice", choices=("mohr-coulomb", "mu-i")),
            *MU_I_PARAMS),
    needs=("viscosity",), check=_check, variant_key="model",
    variants={"mohr-coulomb": Variant(lambda setup, e: mohr_coulomb_for(setup.scene.materials),
                                      doc="eq. 14: mu = (C + p sin Phi) / S*"),
              "mu-i": Variant(lambda setup, e: mu_i_for(setup.scene.materials, e),
                              doc="Jop et al. 2006: |tau| = C + mu(I) p, not in the seed")},
    seed="eq. 14", variable_viscosity=True)
