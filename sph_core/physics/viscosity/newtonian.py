"""Newtonian viscous stress, seed eq. 5: tau = mu* eps, with eps the doubled strain rate of
eq. 6 approximated by eq. 7,

    eps_i^ab = (1 / rho_i) sum_j m_j [(v_j^b - v_i^b) dW/dx^a + (v_j^a - v_i^a) dW/dx^b]
               - (2/3) delta^ab (1 / rho_i) sum_j m_j (v_j - v_i) . grad_i W_ij,

and the effective viscosity mu* of eq. 8: the material's mu, plus mu_t (eq. 9) with
turbulence, eq. 14 for soil, the eq. 16 blend with the suspension model. The stress enters
eq. 3 as tau_i / rho_i^2 + tau_j / rho_j^2."""
from typing import NamedTuple

import numpy as np

from sph_core.physics.declare import term, variant
from sph_core.physics.soil.mohr_coulomb import soil_or
from sph_core.physics.suspension.chezy import suspension_or
from sph_core.physics.turbulence.smagorinsky import strain_magnitude, turbulent_viscosity
from sph_core.physics.wall_stress.extrapolated import pair_stress

TWO_THIRDS = 2.0 / 3.0


class Newtonian(NamedTuple):
    mu: np.ndarray  # (materials,) dynamic viscosity [Pa s]


def newtonian_for(setup, params) -> Newtonian:
    return Newtonian(np.array([m.viscosity for m in setup.scene.materials]))


@term(off=lambda visc, g, vel_visc, j, ai, bi, ci, mj, dwx, dwy, dwz, three_d: g)
def strain_pair(visc, g, vel_visc, j, ai, bi, ci, mj, dwx, dwy, dwz, three_d):
    """Eq. 7's velocity-gradient sums g = (gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz),
    G^ab = sum m_j (v_j^b - v_i^b) dW/dx^a, with neighbour j added; (ai, bi, ci): v_i."""


@variant(strain_pair, Newtonian)
def _strain_pair(visc, g, vel_visc, j, ai, bi, ci, mj, dwx, dwy, dwz, three_d):
    du = vel_visc[j, 0] - ai
    dv = vel_visc[j, 1] - bi
    gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz = g
    gxx += mj * du * dwx
    gxy += mj * dv * dwx
    gyx += mj * du * dwy
    gyy += mj * dv * dwy
    if three_d is not None:
        dq = vel_visc[j, 2] - ci
        gxz += mj * dq * dwx
        gyz += mj * dq * dwy
        gzx += mj * du * dwz
        gzy += mj * dv * dwz
        gzz += mj * dq * dwz
    return gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz


@term(off=lambda visc, g, rho_i, out, i: None)
def strain_store(visc, g, rho_i, out, i):
    """eps of eq. 7 from the sums g into out.strain[i] (xx, yy, zz, xy, xz, yz)."""


@variant(strain_store, Newtonian)
def _strain_store(visc, g, rho_i, out, i):
    gxx, gxy, gxz, gyx, gyy, gyz, gzx, gzy, gzz = g
    inv = 1.0 / rho_i
    div = TWO_THIRDS * (gxx + gyy + gzz)
    out.strain[i, 0] = (2.0 * gxx - div) * inv
    out.strain[i, 1] = (2.0 * gyy - div) * inv
    out.strain[i, 2] = (2.0 * gzz - div) * inv
    out.strain[i, 3] = (gxy + gyx) * inv
    out.strain[i, 4] = (gxz + gzx) * inv
    out.strain[i, 5] = (gyz + gzy) * inv


@term(off=lambda visc, turb, soil, susp, parts, out, i, p_i, inv_rho2: None)
def stress_store(visc, turb, soil, susp, parts, out, i, p_i, inv_rho2):
    """mu* of eq. 8 into out.mu_eff[i] and tau / rho^2 of eq. 5 into out.tau_rho2[i]."""


@variant(stress_store, Newtonian)
def _stress_store(visc, turb, soil, susp, parts, out, i, p_i, inv_rho2):
    m = parts.mat[i]
    e = out.strain[i]
    s_star = strain_magnitude(e[0], e[1], e[2], e[3], e[4], e[5])
    mu_t = turbulent_viscosity(turb, parts.rho[i], s_star)
    mu = soil_or(soil, m, p_i, s_star, visc.mu[m]) + mu_t
    mu = suspension_or(susp, visc, soil, mu_t, p_i, s_star, parts.vel, out, i, mu)
    out.mu_eff[i] = mu
    for c in range(6):
        out.tau_rho2[i, c] = mu * e[c] * inv_rho2


@term(off=lambda visc, wall_stress, parts, out, i, j, rx, ry, rz, dwx, dwy, dwz, three_d, a: a)
def viscous_force(visc, wall_stress, parts, out, i, j, rx, ry, rz, dwx, dwy, dwz, three_d, a):
    """a = (ax, ay, az) with the viscous part of eq. 3 for pair ij added: (tau_i / rho_i^2 +
    tau_j / rho_j^2) . m_j grad_i W_ij (dw holds m_j grad_i W_ij); at a fluid-wall pair the
    wall's tau is the one physics/wall_stress gives."""


@variant(viscous_force, Newtonian)
def _viscous_force(visc, wall_stress, parts, out, i, j, rx, ry, rz, dwx, dwy, dwz, three_d, a):
    txx, tyy, tzz, txy, txz, tyz = pair_stress(wall_stress, out.tau_rho2, parts.rho, parts.movable, i, j,
                                               rx, ry, rz)
    ax, ay, az = a
    ax += txx * dwx + txy * dwy
    ay += txy * dwx + tyy * dwy
    if three_d is not None:
        ax += txz * dwz
        ay += tyz * dwz
        az += txz * dwx + tyz * dwy + tzz * dwz
    return ax, ay, az
