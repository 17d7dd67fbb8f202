"""Recursive coordinate bisection: one box a rank, balanced on the work of the particles in it.

Every rank calls rcb() with its own particles; each cut is found from weight histograms summed
over all ranks (two rounds of BINS bins, so a cut falls within 1/BINS^2 of its box's length of the
balanced one), so the boxes are the same on every rank whatever particles each holds."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sph_core.schema import UsageError

BINS = 256


class Boxes:
    """The ranks' boxes (lo, hi), each (ranks, 3); the outer faces lie at infinity, so the boxes
    tile all space and every position has one owner."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray):
        self.lo, self.hi = lo, hi

    def owner(self, pos: np.ndarray, first: int = 0) -> np.ndarray:
        """The rank whose box holds each position (lo <= x < hi on every axis; -1 for none, a
        non-finite position), rank `first`'s box tried first."""
        out = np.empty(pos.shape[0], np.int32)
        owners(pos, self.lo, self.hi, first, out)
        return out

    def halo(self, pos: np.ndarray, rank: int, reach: float) -> tuple[np.ndarray, np.ndarray]:
        """(rows, counts): the rows of pos (rank's particles) within `reach` of each other rank's
        box, grouped by that rank in rank order, counts[r] of them for rank r."""
        return halo_rows(pos, self.lo, self.hi, rank, reach)


@njit(cache=True)
def owners(pos, lo, hi, first, out):
    for i in range(pos.shape[0]):
        out[i] = -1
        for k in range(lo.shape[0]):
            r = (first + k) % lo.shape[0]
            if (lo[r, 0] <= pos[i, 0] < hi[r, 0] and lo[r, 1] <= pos[i, 1] < hi[r, 1]
                    and lo[r, 2] <= pos[i, 2] < hi[r, 2]):
                out[i] = r
                break


@njit(cache=True)
def _gap2(pos, i, lo, hi, r):
    d2 = 0.0
    for c in range(3):
        g = max(lo[r, c] - pos[i, c], pos[i, c] - hi[r, c], 0.0)
        d2 += g * g
    return d2


@njit(cache=True)
def halo_rows(pos, lo, hi, rank, reach):
    """Boxes.halo: only particles within reach of their own box's faces (the shell) are tested
    against the other boxes, which tile space around it."""
    n, ranks = pos.shape[0], lo.shape[0]
    shell = np.empty(n, np.int64)
    m = 0
    for i in range(n):
        inner = math.inf
        for c in range(3):
            inner = min(inner, pos[i, c] - lo[rank, c], hi[rank, c] - pos[i, c])
        if not inner > reach:
            shell[m] = i
            m += 1
    counts = np.zeros(ranks, np.int64)
    r2 = reach * reach
    for k in range(m):
        for r in range(ranks):
            if r != rank and _gap2(pos, shell[k], lo, hi, r) <= r2:
                counts[r] += 1
    start = np.zeros(ranks + 1, np.int64)
    for r in range(ranks):
        start[r + 1] = start[r] + counts[r]
    rows = np.empty(start[ranks], np.int64)
    fill = start[:ranks].copy()
    for k in range(m):
        for r in range(ranks):
            if r != rank and _gap2(pos, shell[k], lo, hi, r) <= r2:
                rows[fill[r]] = shell[k]
                fill[r] += 1
    return rows, counts


def _cut(comm, x: np.ndarray, weight: np.ndarray, lo: float, hi: float, share: float) -> float:
    """The position along one axis below which `share` of the total weight lies."""
    total = comm.allreduce(float(weight.sum()))
    if total <= 0.0:
        return 0.5 * (lo + hi)
    target = share * total
    below = 0.0
    for _ in range(2):  # a coarse histogram, then one over the bin the cut falls in
        edges = np.linspace(lo, hi, BINS + 1)
        inside = (x >= lo) & (x < hi)
        hist, _ = np.histogram(x[inside], bins=edges, weights=weight[inside])
        hist = comm.allreduce(hist)
        cum = below + np.cumsum(hist)
        k = int(np.searchsorted(cum, target))
        k = min(k, BINS - 1)
        below = cum[k - 1] if k > 0 else below
        lo, hi = edges[k], edges[k + 1]
    return 0.5 * (lo + hi)


def rcb(comm, pos: np.ndarray, weight: np.ndarray, lower, upper, dim: int, min_width: float,
        source: str = "scene") -> Boxes:
    """Boxes for comm.size ranks over the domain [lower, upper]: each cut halves (in weight) the
    ranks' share along the longest side of its box. A box narrower than min_width (the
    neighbour lists' reach) along a cut is refused: too many ranks for the domain."""
    n = comm.size
    lo_all = np.full((n, 3), -np.inf)
    hi_all = np.full((n, 3), np.inf)
    geo_lo = np.zeros(3)
    geo_hi = np.zeros(3)
    geo_lo[:dim], geo_hi[:dim] = lower[:dim], upper[:dim]

    def split(first: int, count: int, mask: np.ndarray, g_lo: np.ndarray, g_hi: np.ndarray,
              o_lo: np.ndarray, o_hi: np.ndarray) -> None:
        if count == 1:
            lo_all[first], hi_all[first] = o_lo, o_hi
            return
        axis = int(np.argmax((g_hi - g_lo)[:dim]))
        left = count // 2
        c = _cut(comm, pos[mask, axis], weight[mask], g_lo[axis], g_hi[axis], left / count)
        narrow = min(c - g_lo[axis], g_hi[axis] - c) < min_width
        if narrow:
            raise UsageError(f"{source}: {n} ranks cut the domain into boxes narrower than the kernel's reach "
                             f"({min_width:.3g} m) along axis {'xyz'[axis]}: run on fewer ranks")
        for side, (start, cnt) in enumerate(((first, left), (first + left, count - left))):
            gl, gh, ol, oh = g_lo.copy(), g_hi.copy(), o_lo.copy(), o_hi.copy()
            if side == 0:
                gh[axis] = oh[axis] = c
                sub = mask & (pos[:, axis] < c)
            else:
                gl[axis] = ol[axis] = c
                sub = mask & (pos[:, axis] >= c)
            split(start, cnt, sub, gl, gh, ol, oh)

    split(0, n, np.ones(pos.shape[0], bool), geo_lo, geo_hi, np.full(3, -np.inf), np.full(3, np.inf))
    if dim == 2:
        lo_all[:, 2], hi_all[:, 2] = -np.inf, np.inf
    return Boxes(lo_all, hi_all)
