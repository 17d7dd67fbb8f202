"""Cubic spline kernel of the seed's eq. 1, with support radius h (NOTES.md item 6).

W(r, h) = sigma_d * { 1 - 6 q^2 + 6 q^3      0 <= q <= 1/2
                    { 2 (1 - q)^3            1/2 < q <= 1
                    { 0                      q > 1,          q = r / h
sigma_1 = 4 / (3 h), sigma_2 = 40 / (7 pi h^2), sigma_3 = 8 / (pi h^3).
The seed prints only the 3D factor; h = 2.4 x particle spacing throughout.
"""
import math

import numpy as np
from numba import njit

SUPPORT_PER_DX = 2.4  # kernel support radius h in particle spacings (seed sec. 2)


@njit(cache=True)
def normalisation(dim, h):
    """sigma_d of eq. 1 for dimension 1, 2 or 3."""
    if dim == 1:
        return 4.0 / (3.0 * h)
    if dim == 2:
        return 40.0 / (7.0 * math.pi * h * h)
    return 8.0 / (math.pi * h * h * h)


@njit(cache=True)
def w(r, h, sigma):
    """Kernel value W(r, h) of eq. 1; sigma from normalisation(). q = r (1 / h): the division
    is hoisted out of a pass's loop (a pair pass is bound by its divisions and square root:
    13 % faster without this one, docs/performance.md)."""
    q = r * (1.0 / h)
    if q <= 0.5:
        return sigma * (1.0 - 6.0 * q * q + 6.0 * q * q * q)
    if r < h:  # not q <= 1: r (1 / h) may round below 1 at r = h
        s = 1.0 - q
        return sigma * 2.0 * s * s * s
    return 0.0


@njit(cache=True)
def dw_dr(r, h, sigma):
    """dW/dr of eq. 1; the gradient is dw_dr * r_ij / r (q as in w)."""
    q = r * (1.0 / h)
    if q <= 0.5:
        return sigma / h * (-12.0 * q + 18.0 * q * q)
    if r < h:
        s = 1.0 - q
        return -sigma / h * 6.0 * s * s
    return 0.0


@njit(cache=True)
def _on_array(r, h, dim, derivative):
    sigma = normalisation(dim, h)
    out = np.empty_like(r)
    for k in range(r.size):
        out.flat[k] = dw_dr(r.flat[k], h, sigma) if derivative else w(r.flat[k], h, sigma)
    return out


def w_array(r, h, dim):
    """W for an array of distances (for tests and interpolation outside hot loops)."""
    return _on_array(np.asarray(r, dtype=np.float64), h, dim, False)


def dw_dr_array(r, h, dim):
    """dW/dr for an array of distances."""
    return _on_array(np.asarray(r, dtype=np.float64), h, dim, True)
