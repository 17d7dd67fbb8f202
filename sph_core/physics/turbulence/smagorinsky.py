"""Smagorinsky eddy viscosity, seed eqs. 8-9 (Smagorinsky 1963, the seed's ref. 8;
SPH form as in Gotoh et al., ref. 4):

mu* = mu + mu_t,   mu_t = rho (C_S h)^2 S*,   S* = sqrt(eps : eps),  C_S = 0.1,
with eps the doubled strain rate of eq. 6 (eq. 7) and h the kernel support radius.
eps : eps runs over the full symmetric tensor, so each off-diagonal counts twice.
"""
import math
from typing import NamedTuple

from numba import njit

from sph_core.physics.declare import Effect, Param, Variant, term, variant

CS = 0.1  # Smagorinsky constant C_S (seed sec. 2.2)


class Smagorinsky(NamedTuple):
    l2: float  # (C_S h)^2, the squared mixing length [m^2]


def smagorinsky_for(cs: float, h: float) -> Smagorinsky:
    """The record of eq. 9 for constant cs and support radius h [m]."""
    return Smagorinsky((cs * h) ** 2)


@njit(cache=True)
def strain_magnitude(exx, eyy, ezz, exy, exz, eyz):
    """S* = sqrt(eps : eps) of eq. 9 from the six components of the symmetric eps [1/s]."""
    return math.sqrt(exx * exx + eyy * eyy + ezz * ezz
                     + 2.0 * (exy * exy + exz * exz + eyz * eyz))


@njit(cache=True)
def eddy_viscosity(l2, rho, s_star):
    """mu_t = rho (C_S h)^2 S* of eq. 9 [Pa s], l2 = (C_S h)^2."""
    return rho * l2 * s_star


@term(off=lambda turb, rho, s_star: 0.0)
def turbulent_viscosity(turb, rho, s_star):
    """mu_t of eq. 9 [Pa s]; 0 when turbulence is off (kernels call the variants below)."""
    return 0.0 if turb is None else eddy_viscosity(turb.l2, rho, s_star)


@variant(turbulent_viscosity, Smagorinsky)
def _turbulent_viscosity(turb, rho, s_star):
    return eddy_viscosity(turb.l2, rho, s_star)


EFFECT = Effect(
    "turbulence", "Smagorinsky eddy viscosity mu_t added to mu", None,
    params=(Param("model", "smagorinsky", "", "closure", kind="choice", choices=("smagorinsky",)),
            Param("cs", CS, "1", "Smagorinsky constant C_S", min=0.0, max=1.0,
                  why="C_S is 0.1 to 0.2 in use")),
    needs=("viscosity",), variant_key="model",
    variants={"smagorinsky": Variant(lambda setup, e: smagorinsky_for(e["cs"], setup.h))}, seed="eqs. 8-9",
    variable_viscosity=True)
