"""Morris laminar viscosity ([effects.viscosity] law = "morris"; Morris, Fox & Zhu 1997), not in
the seed: the viscous term of eq. 3 taken directly from the velocity difference of each pair,

    (dv_i/dt)_visc = sum_j m_j (mu_i + mu_j) (r_ij . grad_i W_ij) / (rho_i rho_j (|r_ij|^2 + eta^2)) v_ij,

eta^2 = 0.01 h_s^2 (h_s = h / 2 the smoothing length) keeping it finite at r -> 0. It needs no
strain rate (eq. 7 is not computed) and conserves linear momentum; at no-slip walls v_j is the
wall particle's mirrored velocity. A Newtonian viscosity for laminar flows: turbulence and the
soil laws, which set mu* from the strain rate, need law = "newtonian"."""
from typing import NamedTuple

import numpy as np

from sph_core.physics.declare import Variant, variant
from sph_core.physics.viscosity.newtonian import strain_pair, strain_store, stress_store, viscous_force

ETA = 0.1  # eta / h_s [-]


class Morris(NamedTuple):
    mu: np.ndarray  # (materials,) dynamic viscosity [Pa s]
    eta2: float  # eta^2 [m^2]


def morris_for(setup, params) -> Morris:
    return Morris(np.array([m.viscosity for m in setup.scene.materials]), (ETA * 0.5 * setup.h) ** 2)


@variant(strain_pair, Morris)
def _strain_pair(visc, g, vel_visc, j, ai, bi, ci, mj, dwx, dwy, dwz, three_d):
    return g  # eq. 7 is not needed


@variant(strain_store, Morris)
def _strain_store(visc, g, rho_i, out, i):
    pass


@variant(stress_store, Morris)
def _stress_store(visc, turb, soil, susp, parts, out, i, p_i, inv_rho2):
    out.mu_eff[i] = visc.mu[parts.mat[i]]


@variant(viscous_force, Morris)
def _viscous_force(visc, wall_stress, parts, out, i, j, rx, ry, rz, dwx, dwy, dwz, three_d, a):
    v = out.vel_visc if out.vel_visc.shape[0] > 0 else parts.vel  # mirrored at no-slip walls
    rho, mu = parts.rho, out.mu_eff
    r_dw = rx * dwx + ry * dwy + rz * dwz  # r_ij . m_j grad_i W_ij
    c = (mu[i] + mu[j]) * r_dw / (rho[i] * rho[j] * (rx * rx + ry * ry + rz * rz + visc.eta2))
    ax, ay, az = a
    ax += c * (v[i, 0] - v[j, 0])
    ay += c * (v[i, 1] - v[j, 1])
    if three_d is not None:
        az += c * (v[i, 2] - v[j, 2])
    return ax, ay, az


VARIANT = Variant(morris_for, excludes=("turbulence", "soil", "suspension"),
                  doc="Morris et al. (1997) laminar viscosity from the pair velocity differences")
