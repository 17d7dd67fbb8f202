"""Chezy suspension-layer viscosity, seed eqs. 15-16 (after Fraccarollo & Capart 2002,
the seed's ref. 3; NOTES.md items 2 and 5).

mu_c* = rho_s C_f |v|^2 / S* + mu_t                                            (15)
with rho_s the soil density and C_f = 0.01 the Chezy friction coefficient. With the
volumetric soil concentration c of a particle and thresholds lower = 0.3, upper = 0.6:
  c <= lower:          mu* = mu_l* + (mu_c* - mu_l*) c / lower                 (16)
  lower < c < upper:   mu* = mu_c*
  c >= upper:          mu* = mu_c* + (mu_s* - mu_c*) (c - upper) / (1 - upper)
mu_l* the liquid's and mu_s* the soil's (eq. 14) viscosity at the particle. The third
branch divides by (1 - upper), not the printed (1 - 0.3), so the blend is continuous
and reaches mu_s* at c = 1 (NOTES.md item 5).

Concentration: a Shepard interpolation over the movable particles around i, itself
included, c_i = sum_soil V_j W_ij / sum_all V_j W_ij with V_j = m_j / rho_j (walls do not
count). Eq. 15 is singular at S* -> 0 like eq. 14; its first term is capped at the
soil's mu_max, the same guard. Phase of a particle: 0 water (c <= lower),
1 suspension (lower < c < upper), 2 soil (c >= upper): the three regimes of eq. 16.
"""
from typing import NamedTuple

import numpy as np
from numba import njit

from sph_core.kernel import w
from sph_core.physics.soil.mohr_coulomb import soil_viscosity
from sph_core.physics.declare import CARRIED, Effect, Field, Param, Variant, term, variant
from sph_core.schema import SceneError

CF = 0.01  # Chezy friction coefficient C_f (seed sec. 2.5; 0.007-0.03 recommended)
LOWER = 0.3  # concentration below which the blend is wetted (eq. 16)
UPPER = 0.6  # concentration above which the blend is dry (eq. 16)
WATER, SUSPENSION, SOIL = 0, 1, 2  # phase labels


class Chezy(NamedTuple):
    cf: float  # C_f of eq. 15
    lower: float  # threshold of eq. 16
    upper: float  # threshold of eq. 16
    rho_s: float  # soil density of eq. 15 [kg/m^3]
    cap: float  # guard on the first term of eq. 15: the soil's mu_max [Pa s]
    liquid: int  # material index whose mu gives mu_l*
    soil: int  # material index whose eq. 14 parameters give mu_s*
    is_soil: np.ndarray  # (materials,) bool: counts as soil in the concentration


def chezy_for(materials, cf: float = CF, lower: float = LOWER, upper: float = UPPER) -> Chezy:
    """The record for scene materials: the one soil material (a friction angle) gives
    rho_s, mu_s* and the cap; the first other material is the liquid."""
    soil = [k for k, m in enumerate(materials) if m.friction_angle is not None]
    liquid = [k for k, m in enumerate(materials) if m.friction_angle is None]
    if len(soil) != 1 or not liquid:
        raise ValueError("the suspension model needs exactly one soil material and a liquid")
    s = materials[soil[0]]
    is_soil = np.array([m.friction_angle is not None for m in materials])
    return Chezy(float(cf), float(lower), float(upper), float(s.rho0), float(s.max_viscosity),
                 liquid[0], soil[0], is_soil)


@njit(cache=True)
def chezy_viscosity(rho_s, cf, v2, s_star, mu_t, cap):
    """Eq. 15: rho_s C_f |v|^2 / S* + mu_t [Pa s], the first term at most cap."""
    tau = rho_s * cf * v2
    if tau >= cap * s_star:
        return cap + mu_t
    return tau / s_star + mu_t


@njit(cache=True)
def blend(c, lower, upper, mu_l, mu_c, mu_s):
    """Eq. 16 with the third branch over (1 - upper) (NOTES.md item 5) [Pa s]."""
    if c <= lower:
        return mu_l + (mu_c - mu_l) * c / lower
    if c < upper:
        return mu_c
    return mu_c + (mu_s - mu_c) * (c - upper) / (1.0 - upper)


def phase_labels(c: np.ndarray, lower: float, upper: float) -> np.ndarray:
    """Phase label per concentration: WATER, SUSPENSION or SOIL, the regimes of eq. 16."""
    return np.where(c <= lower, WATER, np.where(c < upper, SUSPENSION, SOIL)).astype(np.int8)


@term(off=lambda susp, parts, i, w0: (0.0, 0.0))
def concentration_start(susp, parts, i, w0):
    """(soil, all) Shepard sums of eq. 16's concentration with i itself in them."""


@variant(concentration_start, Chezy)
def _concentration_start(susp, parts, i, w0):
    if not parts.movable[i]:
        return 0.0, 0.0
    c_all = parts.mass[i] / parts.rho[i] * w0
    return (c_all if susp.is_soil[parts.mat[i]] else 0.0), c_all


@term(off=lambda susp, c, parts, kern, j, r: c)
def concentration_pair(susp, c, parts, kern, j, r):
    """The sums c = (soil, all) with neighbour j added (movable neighbours only)."""


@variant(concentration_pair, Chezy)
def _concentration_pair(susp, c, parts, kern, j, r):
    if not parts.movable[j]:
        return c
    vw = parts.mass[j] / parts.rho[j] * w(r, kern.h, kern.sigma)
    return (c[0] + vw if susp.is_soil[parts.mat[j]] else c[0]), c[1] + vw


@term(off=lambda susp, c, mat_i, out, i: None)
def concentration_store(susp, c, mat_i, out, i):
    """c_i = soil / all into out.conc; a wall particle with no fluid around takes its material's."""


@variant(concentration_store, Chezy)
def _concentration_store(susp, c, mat_i, out, i):
    if c[1] > 0.0:
        out.conc[i] = c[0] / c[1]
    else:
        out.conc[i] = 1.0 if susp.is_soil[mat_i] else 0.0


@term(off=lambda susp, visc, soil, mu_t, p, s_star, vel, out, i, mu: mu)
def suspension_or(susp, visc, soil, mu_t, p, s_star, vel, out, i, mu):
    """Eq. 16's blend for particle i when the suspension model is on (mu_l* from the liquid's
    mu + mu_t, mu_c* of eq. 15 at |v_i|^2, mu_s* of eq. 14 + mu_t), else mu [Pa s]."""


@variant(suspension_or, Chezy)
def _suspension_or(susp, visc, soil, mu_t, p, s_star, vel, out, i, mu):
    v2 = vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2
    mu_l = visc.mu[susp.liquid] + mu_t
    mu_s = soil_viscosity(soil, susp.soil, p, s_star) + mu_t
    mu_c = chezy_viscosity(susp.rho_s, susp.cf, v2, s_star, mu_t, susp.cap)
    return blend(out.conc[i], susp.lower, susp.upper, mu_l, mu_c, mu_s)


def _check(parsed, table, materials, source):
    if not parsed["lower"] < parsed["upper"] < 1.0:
        raise table.fail("upper", parsed["upper"], f"need lower = {parsed['lower']} < upper < 1")
    soil = [m.name for m in materials if m.is_soil]
    if len(soil) != 1 or len(soil) == len(materials):
        raise SceneError(f"{source}: effects.suspension: needs exactly one soil material and a "
                         f"liquid one (soil materials: {soil})")


EFFECT = Effect(
    "suspension", "Chezy suspension-layer viscosity blended by the soil concentration", None,
    params=(Param("model", "chezy", "", "suspension law", kind="choice", choices=("chezy",)),
            Param("cf", CF, "1", "Chezy friction coefficient C_f", min=0.0, max=1.0,
                  why="0.007 to 0.03 recommended"),
            Param("lower", LOWER, "1", "concentration below which the blend is wetted", positive=True, max=1.0,
                  why="a concentration is a fraction"),
            Param("upper", UPPER, "1", "concentration above which the blend is dry", positive=True, max=1.0,
                  why="a concentration is a fraction")),
    needs=("viscosity", "soil"), fields=(Field("conc", 0, CARRIED),), check=_check, variant_key="model",
    variants={"chezy": Variant(lambda setup, e: chezy_for(setup.scene.materials, e["cf"], e["lower"], e["upper"]))},
    seed="eqs. 15-16", variable_viscosity=True)
