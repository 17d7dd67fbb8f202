"""Cell-linked neighbour search (cell size = kernel support h), O(N) in numba.

A counting sort by cell key (x fastest, then y, then z) gives `order` and `cell_start`, so
the three cells of a row along x are one contiguous range of `order`: a neighbour sweep
visits 3 ranges in 2D and 9 in 3D. The solver puts the particle arrays themselves in that
order every few steps (for memory locality); the sweep reads cells through `order` either
way. Keys are clamped to the grid, so a particle outside the domain still gets a valid
(edge) cell and the distance test stays exact.

The physics passes do not sweep cells: fill_pairs turns one sweep into a neighbour list
per particle (int32 indices), which every pass of the step then reads. The
distance test of a sweep is a branch that the processor cannot predict once particles have
left their lattice (19 neighbours among 43 candidates in 2D, 49 among 260 in 3D): a cell
sweep summing W took 2.85 ms on a 20k-particle dam break after 900 steps, against 1.22 ms on
its initial lattice, the branch-free list build 1.1 ms and a pass over the lists 0.58 ms.
Half-size cells (5 cells a row, 25 rows in 3D) test 31 instead of 43 candidates a particle
in 2D and 162 instead of 260 in 3D (for 19 and 49 neighbours), but measured no faster:
6.6 against 6.0 ms a step of the 20k 2D dam break, 96 against 88 ms of a 100k 3D one.
"""
import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange


class CellGrid(NamedTuple):
    origin: np.ndarray  # (3,) lower corner of the grid [m]
    cell: float  # cell edge, equal to the support radius h [m]
    nx: int
    ny: int
    nz: int  # 1 in 2D


def make_grid(lower, upper, h: float) -> CellGrid:
    """Grid covering the box [lower, upper] (2 or 3 coordinates) with cells of edge
    h (1 + 1e-9): a pair closer than h is never two cells apart after rounding."""
    h = h * (1.0 + 1e-9)
    lo = np.zeros(3)
    hi = np.zeros(3)
    lo[: len(lower)] = lower
    hi[: len(upper)] = upper
    n = [max(1, int(math.ceil((hi[k] - lo[k]) / h))) for k in range(3)]
    if len(lower) == 2:
        n[2] = 1
    return CellGrid(lo, float(h), n[0], n[1], n[2])


@njit(cache=True)
def cell_keys(pos, origin, cell, nx, ny, nz, keys):
    """Cell key of every particle, clamped to the grid."""
    inv = 1.0 / cell
    for i in range(pos.shape[0]):
        cx = min(max(int((pos[i, 0] - origin[0]) * inv), 0), nx - 1)
        cy = min(max(int((pos[i, 1] - origin[1]) * inv), 0), ny - 1)
        cz = min(max(int((pos[i, 2] - origin[2]) * inv), 0), nz - 1)
        keys[i] = cx + nx * (cy + ny * cz)


@njit(cache=True)
def any_outside(pos, movable, lo, hi):
    """Whether a movable particle lies outside the box [lo, hi] (lo, hi: dim coordinates)."""
    for i in range(movable.size):
        if movable[i]:
            for c in range(lo.size):
                if pos[i, c] < lo[c] or pos[i, c] > hi[c]:
                    return True
    return False


@njit(cache=True)
def counting_sort(keys, n_cells, order, cell_start):
    """Stable counting sort: order[k] is the old index of the k-th particle by key;
    particles of cell c occupy [cell_start[c], cell_start[c + 1]) after reordering."""
    cell_start[:] = 0
    for i in range(keys.size):
        cell_start[keys[i] + 1] += 1
    for c in range(n_cells):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    for i in range(keys.size):
        c = keys[i]
        order[fill[c]] = i
        fill[c] += 1


@njit(cache=True)
def is_sorted(keys):
    for i in range(1, keys.size):
        if keys[i] < keys[i - 1]:
            return False
    return True


@njit(cache=True, parallel=True)
def gather_rows(src, order, dst):
    """dst[k] = src[order[k]] for 1D or 2D arrays (rows)."""
    for k in prange(order.size):
        dst[k] = src[order[k]]


@njit(cache=True, inline="always")
def n_rows(nz):
    """Number of contiguous x-rows of cells around a cell: 3 in 2D, 9 in 3D."""
    return 3 if nz == 1 else 9


@njit(cache=True, inline="always")
def row_range(key, k, nx, ny, nz, cell_start):
    """Index range [lo, hi) of the k-th row of the 3 (or 3 x 3) cell rows around
    cell `key`: cells (cx-1..cx+1, cy+dy, cz+dz), empty when the row is off-grid."""
    cx = key % nx
    t = key // nx
    yy = t % ny + k % 3 - 1
    zz = t // ny + (k // 3 - 1 if nz > 1 else 0)
    if yy < 0 or yy >= ny or zz < 0 or zz >= nz:
        return 0, 0
    base = nx * (yy + ny * zz)
    return cell_start[base + max(cx - 1, 0)], cell_start[base + min(cx + 1, nx - 1) + 1]


@njit(cache=True)
def count_neighbours(pos, keys, cell_start, nx, ny, nz, h, counts):
    """Number of particles within h of each particle (itself included), for particles in
    cell order (order = identity): a test helper checking the cell sweep."""
    h2 = h * h
    for i in range(pos.shape[0]):
        n = 0
        for k in range(n_rows(nz)):
            lo, hi = row_range(keys[i], k, nx, ny, nz, cell_start)
            for j in range(lo, hi):
                dx = pos[i, 0] - pos[j, 0]
                dy = pos[i, 1] - pos[j, 1]
                dz = pos[i, 2] - pos[j, 2]
                if dx * dx + dy * dy + dz * dz < h2:
                    n += 1
        counts[i] = n


@njit(cache=True, inline="always")
def separation(xi, yi, zi, pos, j, three_d):
    """r_ij = x_i - x_j and |r_ij|^2 for particle i at (xi, yi, zi); the z part only when
    three_d is not None (None in 2D compiles it out: rz = 0)."""
    rx = xi - pos[j, 0]
    ry = yi - pos[j, 1]
    rz = 0.0
    r2 = rx * rx + ry * ry
    if three_d is not None:
        rz = zi - pos[j, 2]
        r2 += rz * rz
    return rx, ry, rz, r2


@njit(cache=True, inline="always")
def _sweep_pairs(pos, keys, order, cell_start, nx, ny, nz, three_d, h2, i, pairs, s, cap,
                 movable, fluid_before):
    """Neighbours j closer than sqrt(h2) but not at x_i itself (i, and a particle that has
    come to lie exactly on top of i: the kernel gradient is zero there and r_ij / r would be
    0 / 0, NaN in every pair pass), the first `cap` of them written from pairs[s]
    on; returns their count. The particles of cell c are
    order[cell_start[c]:cell_start[c + 1]] (counting_sort), whether or not the arrays have
    been put in that order since. Branch-free: every candidate is written at the next free
    slot and the slot advances only for a neighbour, so the slot after the last neighbour
    (at most pairs[s + cap]) takes a junk index (each list has one spare slot for it).
    With fluid_before (fluid_prefix; None: every neighbour) a wall particle's list holds
    only the movable particles, and rows of cells without any are not swept."""
    xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
    wall_i = not movable[i]
    c = 0
    for k in range(n_rows(nz)):
        lo, hi = row_range(keys[i], k, nx, ny, nz, cell_start)
        if fluid_before is not None:  # nested: numba prunes only a bare "is not None" test
            if wall_i and fluid_before[hi] == fluid_before[lo]:
                continue
        for m in range(lo, hi):
            j = order[m]
            r2 = separation(xi, yi, zi, pos, j, three_d)[3]
            pairs[s + min(c, cap)] = j
            near = (r2 < h2) & (r2 > 0.0)
            if fluid_before is not None:
                near &= movable[j] | (not wall_i)
            c += near
    return c


@njit(cache=True)
def max_displacement(pos, built):
    """Largest distance of a particle from where it was when the lists were built."""
    m2 = 0.0
    for i in range(pos.shape[0]):
        d2 = (pos[i, 0] - built[i, 0]) ** 2 + (pos[i, 1] - built[i, 1]) ** 2 + (pos[i, 2] - built[i, 2]) ** 2
        m2 = max(m2, d2)
    return math.sqrt(m2)


@njit(cache=True)
def fluid_prefix(order, movable, fluid_before):
    """fluid_before[m] = number of movable particles among order[:m] (m = 0..n): the
    movable particles in a range of cells, as a difference."""
    fluid_before[0] = 0
    for m in range(order.size):
        fluid_before[m + 1] = fluid_before[m] + movable[order[m]]


SPREAD_BLOCK = 64  # particles a block of spread_order


@njit(cache=True)
def spread_order(n, spread):
    """A permutation of 0..n-1 in blocks of SPREAD_BLOCK consecutive particles, the blocks
    taken in steps of about 0.618 of their number (coprime with it): any contiguous share of
    `spread` samples the whole index range. The pair passes loop over it, so prange's equal,
    contiguous shares of the loop (one a thread) each get their share of fluid even where the
    particles sorted by cell put all the fluid in one half (walls below the fluid in 3D: a
    pass with all the fluid in one thread ran at the speed of one thread)."""
    blocks = (n + SPREAD_BLOCK - 1) // SPREAD_BLOCK
    stride = max(1, int(0.6180339887 * blocks))
    while math.gcd(stride, blocks) != 1:
        stride += 1
    k = 0
    b = 0
    for _ in range(blocks):
        for i in range(b * SPREAD_BLOCK, min((b + 1) * SPREAD_BLOCK, n)):
            spread[k] = i
            k += 1
        b = (b + stride) % blocks


# spare list slots a particle beyond its neighbour count at the last search, by dimension:
# with 2 (4 in 3D) a second sweep was needed only at the first search, in 900 steps of a
# 20k-particle 2D dam break and 300 of a 30k 3D one (with 2 in 3D: in 34 of 300 steps)
PAIR_SLACK = {2: 2, 3: 4}


@njit(cache=True)
def pair_offsets(pair_count, slack, pair_start):
    """pair_start[i] = sum over k < i of (pair_count[k] + slack + 1): each list has room for
    `slack` neighbours more than it had, and the spare slot of _sweep_pairs."""
    pair_start[0] = 0
    for i in range(pair_count.size):
        pair_start[i + 1] = pair_start[i] + pair_count[i] + slack + 1


@njit(cache=True, parallel=True)
def fill_pairs(pos, keys, order, cell_start, nx, ny, nz, three_d, h, movable, fluid_before, spread,
               pair_start, pairs, pair_count):
    """Neighbour lists in one sweep: particle i's neighbours go to
    pairs[pair_start[i] : pair_start[i] + pair_count[i]], as many as its list's capacity
    (pair_start[i + 1] - pair_start[i] - 1) holds; pair_count[i] is set to the true count.
    With fluid_before (not None) a wall particle lists only movable neighbours (_sweep_pairs).
    Returns the number of lists that overflowed (0: all are complete)."""
    overflow = 0
    for k in prange(spread.size):
        i = spread[k]
        cap = pair_start[i + 1] - pair_start[i] - 1
        c = _sweep_pairs(pos, keys, order, cell_start, nx, ny, nz, three_d, h * h, i, pairs,
                         pair_start[i], cap, movable, fluid_before)
        pair_count[i] = c
        overflow += c > cap
    return overflow
