"""XSPH, seed eq. 13 with Monaghan's sign (NOTES.md item 4):

dx_i/dt = v_i + eps sum_j (m_j / rho_j) (v_j - v_i) W_ij,  eps = 0.1.
The particle moves towards its neighbours' mean velocity."""
from typing import NamedTuple

from sph_core.kernel import w
from sph_core.physics.declare import Effect, Field, Param, term, variant

EPS = 0.1  # XSPH smoothing factor (seed sec. 2.3)


class XSPH(NamedTuple):
    eps: float


@term(off=lambda xsph, s, parts, kern, j, r, du, dv, dq: s)
def xsph_pair(xsph, s, parts, kern, j, r, du, dv, dq):
    """Eq. 13's sum s = (sx, sy, sz) with neighbour j added (v_ji = (du, dv, dq))."""


@variant(xsph_pair, XSPH)
def _xsph_pair(xsph, s, parts, kern, j, r, du, dv, dq):
    c = parts.mass[j] / parts.rho[j] * w(r, kern.h, kern.sigma)
    return s[0] + c * du, s[1] + c * dv, s[2] + c * dq


@term(off=lambda xsph, s, movable_i, out, i: None)
def xsph_store(xsph, s, movable_i, out, i):
    """The eq. 13 drift correction eps s of particle i (0 at walls) into out.xsph_dv."""


@variant(xsph_store, XSPH)
def _xsph_store(xsph, s, movable_i, out, i):
    e = xsph.eps * movable_i  # 0 at walls (a product, not a branch: numba's inliner warns on the branch)
    out.xsph_dv[i, 0] = e * s[0]
    out.xsph_dv[i, 1] = e * s[1]
    out.xsph_dv[i, 2] = e * s[2]


EFFECT = Effect(
    "xsph", "XSPH drift correction towards the neighbours' mean velocity", lambda setup, e: XSPH(e["eps"]),
    params=(Param("eps", EPS, "1", "smoothing factor eps", min=0.0, max=1.0,
                  why="eps > 1 drives a particle past its neighbours' mean velocity"),),
    fields=(Field("xsph_dv", 3),), seed="eq. 13 (Monaghan's sign, NOTES.md item 4)")
