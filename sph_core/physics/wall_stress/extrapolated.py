"""Wall stress extrapolated from the fluid ([boundary] wall_stress = "extrapolated"); not in the seed.

Generalised walls give a wall particle the Shepard mean of the fluid's strain
(physics/walls/generalised.py): the stress at the fluid around it, not at the wall particle.
Where the stress varies across the wall (Couette case 2's inner cylinder, docs/physics.md),
that holds the fluid too weakly. As Adami, Hu & Adams (2012) carry the
pressure to a wall particle with the momentum equation, here each fluid particle f carries
its own stress to a wall particle w of its pair by its stress gradient,

    tau_w = tau_f + (x_w - x_f) . grad tau_f,
    grad tau_f = L_f sum_fluid V_j (tau_j - tau_f) grad_f W_fj,  L_f = [sum_fluid V_j (x_j - x_f) (x) grad_f W_fj]^-1,

the gradient over the fluid neighbours only, corrected so that it is exact for a linear
stress field. Where their spread is too thin for it (an eigenvalue of L_f^-1 below
MIN_SPREAD: a corner or a spray), the gradient is taken as zero and tau_w = tau_f. Both sides
of a fluid-wall pair use this tau_w in eq. 3, so the wall takes the reaction of what it exerts.
"""
import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from sph_core.kernel import dw_dr
from sph_core.linalg import symmetric_cofactors
from sph_core.neighbours import separation
from sph_core.physics.declare import term, variant

MIN_SPREAD = 0.25  # smallest eigenvalue of the fluid's moment matrix for a gradient [-]


class ExtrapolatedWallStress(NamedTuple):
    grad: np.ndarray  # (n, 18): d tau_c / d x_a at [n, 3 c + a], fluid next to walls [Pa/m]


@njit(cache=True, inline="always")
def carried(tau_rho2, grad, f, c, ex, ey, ez, rho_f2, inv_rho_w2):
    """Component c of tau_f / rho_f^2 + tau_w / rho_w^2, tau_w the fluid's stress carried by
    (ex, ey, ez) = x_w - x_f along its gradient."""
    tau_w = tau_rho2[f, c] * rho_f2 + ex * grad[f, 3 * c] + ey * grad[f, 3 * c + 1] + ez * grad[f, 3 * c + 2]
    return tau_rho2[f, c] + tau_w * inv_rho_w2


@term(off=lambda wall_stress, tau_rho2, rho, movable, i, j, rx, ry, rz: mean_stress(tau_rho2, i, j))
def pair_stress(wall_stress, tau_rho2, rho, movable, i, j, rx, ry, rz):
    """tau_i / rho_i^2 + tau_j / rho_j^2 of eq. 3 as (xx, yy, zz, xy, xz, yz), r_ij = (rx, ry,
    rz); for a fluid-wall pair with extrapolated wall stress the wall particle's tau is tau_w
    above."""


@njit(cache=True, inline="always")
def mean_stress(tau_rho2, i, j):
    return (tau_rho2[i, 0] + tau_rho2[j, 0], tau_rho2[i, 1] + tau_rho2[j, 1], tau_rho2[i, 2] + tau_rho2[j, 2],
            tau_rho2[i, 3] + tau_rho2[j, 3], tau_rho2[i, 4] + tau_rho2[j, 4], tau_rho2[i, 5] + tau_rho2[j, 5])


@variant(pair_stress, ExtrapolatedWallStress)
def _pair_stress(wall_stress, tau_rho2, rho, movable, i, j, rx, ry, rz):
    if movable[i] == movable[j]:
        return mean_stress(tau_rho2, i, j)
    if movable[i]:
        f, wl, ex, ey, ez = i, j, -rx, -ry, -rz  # x_w - x_f = -r_ij
    else:
        f, wl, ex, ey, ez = j, i, rx, ry, rz
    g, rf2, inv_w2 = wall_stress.grad, rho[f] * rho[f], 1.0 / (rho[wl] * rho[wl])
    return (carried(tau_rho2, g, f, 0, ex, ey, ez, rf2, inv_w2),
            carried(tau_rho2, g, f, 1, ex, ey, ez, rf2, inv_w2),
            carried(tau_rho2, g, f, 2, ex, ey, ez, rf2, inv_w2),
            carried(tau_rho2, g, f, 3, ex, ey, ez, rf2, inv_w2),
            carried(tau_rho2, g, f, 4, ex, ey, ez, rf2, inv_w2),
            carried(tau_rho2, g, f, 5, ex, ey, ez, rf2, inv_w2))


@njit(cache=True, inline="always")
def spread_enough(m00, m11, m22, m01, m02, m12):
    """Whether the symmetric moment matrix has no eigenvalue below MIN_SPREAD: M - MIN_SPREAD I
    positive definite, by its leading principal minors (Sylvester's criterion)."""
    a, b, c = m00 - MIN_SPREAD, m11 - MIN_SPREAD, m22 - MIN_SPREAD
    return (a > 0.0 and a * b - m01 * m01 > 0.0
            and a * (b * c - m12 * m12) - m01 * (m01 * c - m12 * m02) + m02 * (m01 * m12 - b * m02) > 0.0)


@njit(cache=True, parallel=True, error_model="numpy")
def stress_gradient_pass(parts, lists, kern, out):
    """grad tau of every fluid particle with a wall particle among its neighbours (else 0),
    into out.stress_grad."""
    pos, mass, rho, movable = parts.pos, parts.mass, parts.rho, parts.movable
    pair_start, pair_count, pairs, spread = lists
    h, sigma, three_d = kern.h, kern.sigma, kern.three_d
    tau_rho2, grad = out.tau_rho2, out.stress_grad
    n_c = 6 if three_d is not None else 4  # 2D: xx, yy, zz, xy (xz, yz vanish)
    for k in prange(spread.size):
        i = spread[k]
        for c in range(18):
            grad[i, c] = 0.0
        if not movable[i]:
            continue
        start, stop = pair_start[i], pair_start[i] + pair_count[i]
        near = False
        for slot in range(start, stop):
            if not movable[pairs[slot]]:
                near = True
                break
        if not near:
            continue
        m00 = m11 = m01 = m02 = m12 = 0.0
        m22 = 0.0 if three_d is not None else 1.0
        for slot in range(start, stop):  # into grad[i]: sum_j V_j (tau_j - tau_i) grad_i W_ij
            j = pairs[slot]
            if not movable[j]:
                continue
            rx, ry, rz, r2 = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos, j, three_d)
            r = math.sqrt(r2)
            f = dw_dr(r, h, sigma) / r * mass[j] / rho[j]  # 0 beyond h
            gx, gy, gz = f * rx, f * ry, f * rz  # V_j grad_i W_ij; x_j - x_i = -r_ij
            m00 -= rx * gx
            m11 -= ry * gy
            m01 -= rx * gy
            if three_d is not None:
                m22 -= rz * gz
                m02 -= rx * gz
                m12 -= ry * gz
            for c in range(n_c):
                d = tau_rho2[j, c] * rho[j] * rho[j] - tau_rho2[i, c] * rho[i] * rho[i]
                grad[i, 3 * c] += d * gx
                grad[i, 3 * c + 1] += d * gy
                grad[i, 3 * c + 2] += d * gz
        if not spread_enough(m00, m11, m22, m01, m02, m12):
            for c in range(18):
                grad[i, c] = 0.0
            continue
        c00, c11, c22, c01, c02, c12, det = symmetric_cofactors(m00, m11, m22, m01, m02, m12)
        inv_det = 1.0 / det
        for c in range(n_c):  # grad_a = sum_b g_b (M^-1)_ba
            g0, g1, g2 = grad[i, 3 * c], grad[i, 3 * c + 1], grad[i, 3 * c + 2]
            grad[i, 3 * c] = (g0 * c00 + g1 * c01 + g2 * c02) * inv_det
            grad[i, 3 * c + 1] = (g0 * c01 + g1 * c11 + g2 * c12) * inv_det
            grad[i, 3 * c + 2] = (g0 * c02 + g1 * c12 + g2 * c22) * inv_det
