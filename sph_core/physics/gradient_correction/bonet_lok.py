"""Kernel gradient correction (Bonet & Lok 1999) of the pressure force; not in the seed.

With the kernel support holding a few dozen neighbours, the plain gradient of eq. 3 is not
exact even for a linear pressure field on a disordered particle set, and waves lose height
along a tank whatever dx (the over-damping of Colagrossi et al. 2013, Phys. Rev. E 87). The
correction replaces grad_i W_ij of the pressure term by L_i grad_i W_ij with

    M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij    (symmetric: grad_i W_ij is along x_i - x_j),
    L_i = [w_i M_i + (1 - w_i) I]^-1,

so that, where w_i = 1, sum_j V_j (f_j - f_i) L_i grad_i W_ij is exact for any linear f. The pair force
-m_i m_j (p_i / rho_i^2 L_i + p_j / rho_j^2 L_j) grad_i W_ij stays antisymmetric: momentum is
conserved. Near the free surface the kernel is cut off and M_i tends to singular; the weight
w_i = clamp((Gamma_i - fade) / (full - fade), 0, 1) with the kernel sum
Gamma_i = sum_j V_j W_ij (i and walls included; 1 inside the fluid, about 1/2 at its surface)
fades the correction out there: none at and below Gamma = fade, all of it from Gamma = full on.
Wall particles keep L = I (generalised walls fill the fluid's kernel near them).
Schulze, Zago, Bilotta & Dalrymple (2025, arXiv:2511.10064) study this remedy for waves
(measurements: docs/physics.md).
"""
import math
from typing import NamedTuple

from numba import njit, prange

from sph_core.kernel import dw_dr, w
from sph_core.linalg import symmetric_cofactors
from sph_core.neighbours import separation
from sph_core.physics.declare import Effect, Field, Param, variant

FADE = 0.5  # kernel sum at and below which the correction is off [-]
FULL = 1.0  # kernel sum from which it is applied in full [-]


class GradientCorrection(NamedTuple):
    fade: float
    full: float


@njit(cache=True, inline="always")
def corrected(corr, i, gx, gy, gz, three_d):
    """L_i g for a kernel gradient g (z terms only in 3D)."""
    cx = corr[i, 0] * gx + corr[i, 3] * gy
    cy = corr[i, 3] * gx + corr[i, 1] * gy
    cz = 0.0
    if three_d is not None:
        cx += corr[i, 4] * gz
        cy += corr[i, 5] * gz
        cz = corr[i, 4] * gx + corr[i, 5] * gy + corr[i, 2] * gz
    return cx, cy, cz


def pressure_force(kgc, corr, i, j, pi, pj, dwx, dwy, dwz, three_d, a):
    """a = (ax, ay, az) with the pressure part of eq. 3 for pair ij added,
    -(p_i / rho_i^2 + p_j / rho_j^2) m_j grad_i W_ij (pi, pj: p / rho^2; dw holds m_j grad_i W_ij),
    with the corrected gradients L_i grad W, L_j grad W when the correction is on."""


@variant(pressure_force, None)
def _pressure_force_plain(kgc, corr, i, j, pi, pj, dwx, dwy, dwz, three_d, a):
    ax, ay, az = a
    pp = pi + pj
    ax -= pp * dwx
    ay -= pp * dwy
    if three_d is not None:
        az -= pp * dwz
    return ax, ay, az


@variant(pressure_force, GradientCorrection)
def _pressure_force(kgc, corr, i, j, pi, pj, dwx, dwy, dwz, three_d, a):
    ax, ay, az = a
    gix, giy, giz = corrected(corr, i, dwx, dwy, dwz, three_d)
    gjx, gjy, gjz = corrected(corr, j, dwx, dwy, dwz, three_d)
    ax -= pi * gix + pj * gjx
    ay -= pi * giy + pj * gjy
    az -= pi * giz + pj * gjz
    return ax, ay, az


@njit(cache=True, parallel=True, error_model="numpy")
def correction_pass(parts, lists, kern, kgc, out):
    """L_i of each particle into out.corr as 6 components (xx, yy, zz, xy, xz, yz); I at walls."""
    pos, mass, rho, movable, corr = parts.pos, parts.mass, parts.rho, parts.movable, out.corr
    h, sigma, three_d = kern.h, kern.sigma, kern.three_d
    pair_start, pair_count, pairs, spread = lists
    w0 = w(0.0, h, sigma)
    for k in prange(spread.size):
        i = spread[k]
        corr[i, 0] = corr[i, 1] = corr[i, 2] = 1.0
        corr[i, 3] = corr[i, 4] = corr[i, 5] = 0.0
        if not movable[i]:
            continue
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        gam = mass[i] / rho[i] * w0
        mxx = myy = mzz = mxy = mxz = myz = 0.0
        for slot in range(pair_start[i], pair_start[i] + pair_count[i]):
            j = pairs[slot]
            rx, ry, rz, r2 = separation(xi, yi, zi, pos, j, three_d)
            r = math.sqrt(r2)
            vj = mass[j] / rho[j]
            gam += vj * w(r, h, sigma)
            f = -vj * dw_dr(r, h, sigma) / r  # (x_j - x_i)^a grad_b W = -r^a r^b dW/dr / r
            mxx += f * rx * rx
            myy += f * ry * ry
            mxy += f * rx * ry
            if three_d is not None:
                mzz += f * rz * rz
                mxz += f * rx * rz
                myz += f * ry * rz
        wt = min(max((gam - kgc.fade) / (kgc.full - kgc.fade), 0.0), 1.0)
        if wt == 0.0:
            continue
        a, b, c = wt * mxx + 1.0 - wt, wt * myy + 1.0 - wt, wt * mzz + 1.0 - wt
        d, e, g = wt * mxy, wt * mxz, wt * myz
        if three_d is None:
            det = a * b - d * d
            if det <= 1e-6:
                continue
            corr[i, 0] = b / det
            corr[i, 1] = a / det
            corr[i, 3] = -d / det
        else:
            c00, c11, c22, c01, c02, c12, det = symmetric_cofactors(a, b, c, d, e, g)
            if det <= 1e-6:
                continue
            corr[i, 0] = c00 / det
            corr[i, 1] = c11 / det
            corr[i, 2] = c22 / det
            corr[i, 3] = c01 / det
            corr[i, 4] = c02 / det
            corr[i, 5] = c12 / det


def _check(parsed, table, materials, source):
    if not parsed["fade"] < parsed["full"] <= 1.5:
        raise table.fail("full", parsed["full"], f"need fade = {parsed['fade']} < full <= 1.5 (kernel sums)")


EFFECT = Effect(
    "gradient_correction", "Bonet-Lok corrected kernel gradients in the pressure force",
    lambda setup, e: GradientCorrection(e["fade"], e["full"]),
    params=(Param("fade", FADE, "1", "kernel sum at and below which the correction is off", min=0.0, max=1.5,
                  why="a full kernel sum is 1"),
            Param("full", FULL, "1", "kernel sum from which it is applied in full", min=0.0, max=1.5,
                  why="a full kernel sum is 1")),
    fields=(Field("corr", 6),), check=_check, seed="not in the seed")
