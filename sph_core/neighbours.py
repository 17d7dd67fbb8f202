"""Cell-linked neighbour search, O(N) in numba: cells of the support radius h across (y, z)
and of h / split along x.

A counting sort by cell key (x fastest, then y, then z) gives `order` and `cell_start`, so
a row of cells along x is one contiguous range of `order`: the rows around a particle are 3
in 2D and 9 in 3D (the half sweep visits those ahead of it), each clipped to the cells along
x that the circle (sphere) of radius h around the particle reaches, and rows it misses are
skipped: with split 4 a sweep tests 0.71 of the candidates of whole cells of h (2D and 3D
dam breaks), in as many rows and the same memory order (finer cells across as well cost
more rows and locality: docs/performance.md). The solver puts the particle arrays
themselves in that order every few steps (for memory locality); the sweep reads cells
through `order` either way. Keys are clamped to the grid, so a particle outside the domain
still gets a valid (edge) cell, edge rows reach out to infinity, and the distance test stays
exact.

The physics passes do not sweep cells: fill_pairs turns one half sweep (each pair tested
once, from the lower slot, through the rows ahead of it) into a neighbour list per particle
(int32 indices), which every pass of the step then reads. NeighbourLists keeps them up to
date for the solver: keys, sort, lists, the optional skin and the reordering of the particle
arrays (measurements of the variants: docs/physics.md and docs/performance.md).
"""
import math
from typing import NamedTuple

import numba
import numpy as np
from numba import njit, prange

from sph_core.bundles import PairLists


SPLIT = 4  # cells along x in one support radius (measured: docs/performance.md)


class CellGrid(NamedTuple):
    origin: np.ndarray  # (3,) lower corner of the grid [m]
    cell: float  # cell edge across (y, z), the support radius h [m]
    nx: int
    ny: int
    nz: int  # 1 in 2D
    split: int  # cells along x are cell / split long


def make_grid(lower, upper, h: float, split: int = 1) -> CellGrid:
    """Grid covering the box [lower, upper] (2 or 3 coordinates) with cells of edge
    h (1 + 1e-9) across and h (1 + 1e-9) / split along x: a pair closer than h is never
    two rows apart after rounding."""
    h = h * (1.0 + 1e-9)
    lo = np.zeros(3)
    hi = np.zeros(3)
    lo[: len(lower)] = lower
    hi[: len(upper)] = upper
    n = [max(1, int(math.ceil((hi[k] - lo[k]) / (h / split if k == 0 else h)))) for k in range(3)]
    if len(lower) == 2:
        n[2] = 1
    return CellGrid(lo, float(h), n[0], n[1], n[2], int(split))


@njit(cache=True)
def cell_keys(pos, origin, cell, split, nx, ny, nz, keys):
    """Cell key of every particle, clamped to the grid."""
    inv = 1.0 / cell
    inv_x = split / cell
    for i in range(pos.shape[0]):
        cx = min(max(int((pos[i, 0] - origin[0]) * inv_x), 0), nx - 1)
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
        cell_start[c + 1] += cell_start[c]  # the end of cell c
    for i in range(keys.size - 1, -1, -1):  # from the back: stable, and no buffer to allocate
        c = keys[i]
        cell_start[c + 1] -= 1
        order[cell_start[c + 1]] = i
    for c in range(n_cells):  # cell_start[c + 1] is the start of cell c now
        cell_start[c] = cell_start[c + 1]
    cell_start[n_cells] = keys.size


@njit(cache=True)
def is_sorted(keys):
    for i in range(1, keys.size):
        if keys[i] < keys[i - 1]:
            return False
    return True


def gather_rows(src, order, dst):
    """dst[k] = src[order[k]] for 1D or 2D arrays (rows). Element by element: a row assigned
    whole makes numba compile its shape-mismatch message, seconds of a cold start."""
    (_gather_1d if src.ndim == 1 else _gather_2d)(src, order, dst)


@njit(cache=True, parallel=True)
def _gather_1d(src, order, dst):
    for k in prange(order.size):
        dst[k] = src[order[k]]


@njit(cache=True, parallel=True)
def _gather_2d(src, order, dst):
    for k in prange(order.size):
        i = order[k]
        for c in range(src.shape[1]):
            dst[k, c] = src[i, c]


@njit(cache=True, inline="always")
def n_rows(nz):
    """Number of rows of cells along x around a cell: 3 in 2D, 9 in 3D."""
    return 3 if nz == 1 else 9


@njit(cache=True, inline="always")
def _gap(v, c, n, low, cell):
    """Distance from coordinate v to the slab of cell index c (of n) along one axis; the
    first and last slabs reach out to infinity (keys are clamped into them)."""
    lo = low + c * cell
    if v < lo and c > 0:
        return lo - v
    if v > lo + cell and c < n - 1:
        return v - lo - cell
    return 0.0


@njit(cache=True)
def sphere_frame(x, key, origin, cell, split, nx, ny, nz):
    """What the rows around the point x in cell `key` share: the cell's (y, z) indices and
    the squared distances from x to the slabs of cells y - 1, y, y + 1 and z - 1, z, z + 1
    (-1: off-grid; conservative by a relative 1e-9), and the inverse cell length along x."""
    t = key // nx
    cy, cz = t % ny, t // ny
    slack = 1e-9 * cell
    gy0 = _slab_gap2(x[1], cy - 1, ny, origin[1], cell, slack)
    gy2 = _slab_gap2(x[1], cy + 1, ny, origin[1], cell, slack)
    gz0 = gz2 = -1.0
    if nz > 1:
        gz0 = _slab_gap2(x[2], cz - 1, nz, origin[2], cell, slack)
        gz2 = _slab_gap2(x[2], cz + 1, nz, origin[2], cell, slack)
    return cy, cz, gy0, gy2, gz0, gz2, split / cell


@njit(cache=True, inline="always")
def _slab_gap2(v, c, n, low, cell, slack):
    """Squared distance from coordinate v to the slab of cell index c (of n), -1.0 off-grid."""
    if c < 0 or c >= n:
        return -1.0
    g = max(_gap(v, c, n, low, cell) - slack, 0.0)
    return g * g


@njit(cache=True)
def frame_row(x, frame, k, origin, cell, nx, ny, nz, h2, cell_start):
    """Index range [lo, hi) of `order` in the k-th of the 3 (3 x 3) rows of cells along x
    around the frame's cell (y and z offsets -1..1), clipped to the cells that can hold
    points closer than sqrt(h2) to the point x; empty when the row is off-grid or beyond
    sqrt(h2). Conservative by a relative 1e-9: a pair the exact test accepts is never cut."""
    cy, cz, gy0, gy2, gz0, gz2, inv_x = frame
    a, b = k % 3, (k // 3 if nz > 1 else 1)
    gy = gy0 if a == 0 else (gy2 if a == 2 else 0.0)
    gz = gz0 if b == 0 else (gz2 if b == 2 else 0.0)
    if gy < 0.0 or gz < 0.0:
        return 0, 0
    r2 = h2 - gy - gz
    if r2 <= 0.0:
        return 0, 0
    rx = math.sqrt(r2) + 1e-9 * cell
    x0 = min(max(int(math.floor((x[0] - rx - origin[0]) * inv_x)), 0), nx - 1)
    x1 = min(max(int(math.floor((x[0] + rx - origin[0]) * inv_x)), 0), nx - 1)
    base = nx * (cy + a - 1 + ny * (cz + b - 1 if nz > 1 else 0))
    return cell_start[base + x0], cell_start[base + x1 + 1]


@njit(cache=True, inline="always")
def sphere_row(x, key, k, origin, cell, split, nx, ny, nz, h2, cell_start):
    """frame_row for one row (tests, the profile): [lo, hi) of `order` in the k-th row of
    cells around cell `key` within sqrt(h2) of the point x."""
    frame = sphere_frame(x, key, origin, cell, split, nx, ny, nz)
    return frame_row(x, frame, k, origin, cell, nx, ny, nz, h2, cell_start)


@njit(cache=True)
def count_neighbours(pos, keys, cell_start, origin, cell, split, nx, ny, nz, h, counts):
    """Number of particles within h of each particle (itself included), for particles in
    cell order (order = identity): a test helper checking the cell sweep."""
    h2 = h * h
    for i in range(pos.shape[0]):
        n = 0
        for k in range(n_rows(nz)):
            lo, hi = sphere_row(pos[i], keys[i], k, origin, cell, split, nx, ny, nz, h2, cell_start)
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


SPREAD_BLOCKS = 64  # blocks of spread_order (fewer for small particle counts)
SPREAD_MIN = 64  # particles a block at least


@njit(cache=True)
def spread_order(n, spread):
    """A permutation of 0..n-1 in SPREAD_BLOCKS blocks of consecutive particles (at least
    SPREAD_MIN each), the blocks taken in steps of about 0.618 of their number (coprime with
    it): any contiguous share of `spread` samples the whole index range. The pair passes loop
    over it, so prange's equal, contiguous shares of the loop (one a thread) each get their
    share of fluid even where the particles sorted by cell put all the fluid in one half
    (walls below the fluid in 3D: a pass with all the fluid in one thread ran at the speed of
    one thread). Blocks of n / 64 rather than 64 particles keep a thread's neighbours in its
    caches from one particle to the next: the 3D dam break's step 0.94 of what it was at 100k
    particles and 0.91 at 1M, the 2D one the same (docs/performance.md)."""
    size = max(SPREAD_MIN, (n + SPREAD_BLOCKS - 1) // SPREAD_BLOCKS)
    blocks = (n + size - 1) // size
    stride = max(1, int(0.6180339887 * blocks))
    while math.gcd(stride, blocks) != 1:
        stride += 1
    k = 0
    b = 0
    for _ in range(blocks):
        for i in range(b * size, min((b + 1) * size, n)):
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
    `slack` neighbours more than it had, and the spare slot of _sweep_ahead."""
    pair_start[0] = 0
    for i in range(pair_count.size):
        pair_start[i + 1] = pair_start[i] + pair_count[i] + slack + 1


# the half sweep's chunks are taken in this many rounds (colours), each one parallel loop
PHASES = 4
CHUNKS = 64  # chunks at least: each at least 1 / CHUNKS of the particles
SWEEP_WORK = 4  # a particle's sweep costs about as much as this many list entries


@njit(cache=True)
def sweep_chunks(keys, order, cell_start, nx, ny, nz, split, pair_count, threads):
    """The chunks of sorted slots the half sweep hands out, chunk c being slots
    [chunk[c], chunk[c + 1]), and the thread owner[c] of each. A slot's sweep writes only to
    slots below m + band, band the farthest cell_start its rows ahead reach; chunks at least
    band / (PHASES - 1) long make chunks c and c + PHASES write disjoint lists, so each round
    (c mod PHASES) runs in parallel without two threads writing one list. A round's chunks go
    to the threads largest first, each to the least loaded (work: the last lists' lengths)."""
    n = order.size
    reach = nx * ny + nx + split + 2 if nz > 1 else nx + split + 2  # keys ahead a row can reach
    n_cells = cell_start.size - 1
    band = 1
    for m in range(n):
        band = max(band, cell_start[min(keys[order[m]] + reach, n_cells)] - m)
    length = max((band + PHASES - 2) // (PHASES - 1), (n + CHUNKS - 1) // CHUNKS, 1)
    count = max((n + length - 1) // length, 1)
    chunk = np.empty(count + 1, np.int64)
    work = np.zeros(count, np.int64)
    for c in range(count):
        chunk[c] = c * length
        for m in range(c * length, min(n, (c + 1) * length)):
            work[c] += pair_count[order[m]] + SWEEP_WORK
    chunk[count] = n
    owner = np.zeros(count, np.int64)
    load = np.zeros(threads, np.int64)
    for phase in range(PHASES):
        load[:] = 0
        for _ in range(phase, count, PHASES):  # the largest chunk left to the least loaded thread
            big = -1
            for c in range(phase, count, PHASES):
                if work[c] >= 0 and (big < 0 or work[c] > work[big]):
                    big = c
            t = np.argmin(load)
            owner[big] = t
            load[t] += work[big]
            work[big] = -1
    return chunk, owner


@njit(cache=True, parallel=True)
def fill_pairs(pos, keys, order, cell_start, origin, cell, split, nx, ny, nz, three_d, h, movable, fluid_before,
               chunk, owner, threads, listed, pair_start, pairs, pair_count):
    """Neighbour lists in one half sweep: particle i's neighbours go to
    pairs[pair_start[i] : pair_start[i] + pair_count[i]], as many as its list's capacity
    (pair_start[i + 1] - pair_start[i] - 1) holds; pair_count[i] is set to the true count.
    Each pair is tested once, from the particle of the lower sorted slot, which sweeps only
    the rows of cells ahead of it (its own row from the next slot on: a half of the
    candidates) and writes the pair into both lists; the chunks of sweep_chunks run round by
    round, each on its owner of `threads`, so no two threads write one list. Only particles
    [0, listed) get lists (the owned ones on an MPI rank). With fluid_before (not None; fluid_prefix) a wall particle
    lists only movable neighbours, and its rows of cells without any are not swept.
    Neighbours: closer than h but not at x_i itself (a particle that came to lie exactly on
    top of i: the kernel gradient is zero there, and r_ij / r would be 0 / 0, NaN in every
    pass). Returns the number of lists that overflowed (0: all are complete)."""
    for i in prange(pair_count.size):
        pair_count[i] = 0
    h2 = h * h
    own = n_rows(nz) // 2  # the row of i's own cell; the rows after it lie ahead
    n_chunks = chunk.size - 1
    for phase in range(PHASES):
        for t in prange(threads):
            for c in range(phase, n_chunks, PHASES):
                if owner[c] != t:
                    continue
                for m in range(chunk[c], chunk[c + 1]):
                    _sweep_ahead(pos, keys, order, cell_start, origin, cell, split, nx, ny, nz, three_d, h2, movable,
                                 fluid_before, listed, pair_start, pairs, pair_count, m, own)
    overflow = 0
    for i in prange(listed):
        overflow += pair_count[i] > pair_start[i + 1] - pair_start[i] - 1
    return overflow


@njit(cache=True, inline="always")
def _sweep_ahead(pos, keys, order, cell_start, origin, cell, split, nx, ny, nz, three_d, h2, movable, fluid_before,
                 listed, pair_start, pairs, pair_count, m, own):
    """The pairs of the particle at sorted slot m with the particles ahead of it, into both
    lists. Its own list is written branch-free: every candidate at the next free slot (at most
    the spare one, pairs[start + cap]), which advances only for a neighbour."""
    i = order[m]
    xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
    wall_i = not movable[i]
    mine = i < listed
    si = pair_start[i]
    cap = pair_start[i + 1] - si - 1
    ci = pair_count[i]  # what the particles behind it have written already
    frame = sphere_frame(pos[i], keys[i], origin, cell, split, nx, ny, nz)
    for k in range(own, n_rows(nz)):
        lo, hi = frame_row(pos[i], frame, k, origin, cell, nx, ny, nz, h2, cell_start)
        if k == own:
            lo = m + 1  # slot m lies in its own row: the rest of the row is ahead
        if fluid_before is not None:  # nested: numba prunes only a bare "is not None" test
            if wall_i and fluid_before[hi] == fluid_before[lo]:
                continue
        for mm in range(lo, hi):
            j = order[mm]
            r2 = separation(xi, yi, zi, pos, j, three_d)[3]
            near = (r2 < h2) & (r2 > 0.0)
            if fluid_before is not None:
                near &= movable[j] | (not wall_i)
            if mine:
                pairs[si + min(ci, cap)] = j
                ci += near
            if near and j < listed:
                cj = pair_count[j]
                if cj < pair_start[j + 1] - pair_start[j] - 1:
                    pairs[pair_start[j] + cj] = i
                pair_count[j] = cj + 1
    if mine:
        pair_count[i] = ci


# steps between reorderings of the particle arrays by cell (for memory locality); in between,
# the neighbour search reads the cells through the counting sort's order
REORDER_EVERY = 10
EMPTY = np.zeros((0, 3))
# the state save_state keeps (order is read until the next sort)
STATE = ("keys", "order", "cell_start", "pair_count", "pos_built")


class NeighbourLists:
    """Cell keys, the counting sort, the neighbour lists within h_list = (1 + skin) h, and every
    REORDER_EVERY steps the particle arrays put in cell order. With a skin the lists are kept
    until some particle has moved half of it since they were built (pos_built)."""

    def __init__(self, lower, upper, h: float, skin: float, n: int, dim: int, walls_fluid_only: bool,
                 source: str = "scene"):
        from sph_core.schema import SceneError
        self.dim = dim
        self.three_d = True if dim == 3 else None
        self.skin = skin * h
        self.h_list = h + self.skin
        self.grid = make_grid(lower, upper, self.h_list, SPLIT)
        self.n_cells = self.grid.nx * self.grid.ny * self.grid.nz
        if self.n_cells >= 2 ** 31 or n >= 2 ** 31:  # keys and order are int32
            raise SceneError(f"{source}: domain: {self.n_cells} cells of {self.grid.cell:.3g} m and "
                             f"{n} particles; at most 2^31 - 1 each (shrink [domain] or raise dx)")
        self.walls_fluid_only = walls_fluid_only  # a wall's list holds only fluid
        self.keys = np.zeros(n, np.int32)  # int32 saves 8 bytes a particle
        self.order = np.zeros(n, np.int32)
        self.cell_start = np.zeros(self.n_cells + 1, np.int64)
        self.pair_start = np.zeros(n + 1, np.int64)
        self.pair_count = np.zeros(n, np.int32)
        self.pairs = np.zeros(0, np.int32)
        self.pos_built = EMPTY
        self.last_reorder = 0
        self.fluid_before = None  # movable particles before each sorted slot (fluid_prefix)
        self.spread = np.zeros(0, np.int32)  # the pair passes' loop order (spread_order)
        self.scratch: dict = {}  # spare gather buffers, by (dtype, shape)
        self.owned = None  # on one of several MPI ranks: lists only for particles [0, owned)

    def update(self, particles, steps: int, fields) -> None:
        """After the particles moved: keys, sort and lists, unless the skin still covers them;
        every REORDER_EVERY steps the particle arrays and `fields` put in cell order."""
        p = particles
        if self.skin > 0.0:
            if self.pos_built.shape[0] == p.n and max_displacement(p.pos, self.pos_built) <= 0.5 * self.skin:
                return
        self.sort(p, steps, fields)
        self.find_pairs(p)

    def sort(self, particles, steps: int, fields, may_reorder: bool = True) -> None:
        """Keys and the counting sort; every REORDER_EVERY steps (rebuilds with a skin: that many
        steps after the last reordering) the particle arrays and `fields` put in cell order
        (not with may_reorder False: the sort's buffers, effects.SORT_BUFFERS, are live)."""
        p, g = particles, self.grid
        due = may_reorder and self.reorder_due(steps)
        cell_keys(p.pos, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, self.keys)
        counting_sort(self.keys, self.n_cells, self.order, self.cell_start)
        if due and not np.array_equal(self.order, np.arange(p.n)):
            self.reorder(particles, fields)
            self.order[:] = np.arange(p.n)  # the arrays are in cell order now
            self.last_reorder = steps

    def reorder_due(self, steps: int) -> bool:
        """Whether a sort at this step puts the arrays in cell order (every REORDER_EVERY steps;
        with a skin, whose rebuilds are steps apart, that many steps after the last one)."""
        if self.skin > 0.0:
            return steps - self.last_reorder >= REORDER_EVERY
        return steps % REORDER_EVERY == 0

    def find_pairs(self, particles, pos=None) -> None:
        """Lists at the current positions (or at `pos`: the ones a restored run was using): one
        sweep into lists sized by the last counts plus PAIR_SLACK, a second one only where a
        list overflowed (then sized by the counts just found)."""
        p, g = particles, self.grid
        if self.skin > 0.0 and pos is None:
            if self.pos_built.shape != p.pos.shape:
                self.pos_built = np.empty_like(p.pos)
            self.pos_built[:] = p.pos  # into the same buffer at every rebuild
        pos = p.pos if pos is None else pos
        listed = p.n if self.owned is None else self.owned
        if self.spread.size != listed or self.pair_start.size != p.n + 1:  # the first search, or n changed
            self.pair_start = np.zeros(p.n + 1, np.int64)
            self.spread = np.zeros(listed, np.int32)
            spread_order(listed, self.spread)
            self.fluid_before = np.zeros(p.n + 1, np.int32) if self.walls_fluid_only else None
        if self.pair_count.size != p.n:
            self.pair_count = np.zeros(p.n, np.int32)
        if self.fluid_before is not None:
            fluid_prefix(self.order, p.movable, self.fluid_before)
        threads = numba.get_num_threads()
        chunk, owner = sweep_chunks(self.keys, self.order, self.cell_start, g.nx, g.ny, g.nz, g.split,
                                    self.pair_count, threads)
        sweep = (pos, self.keys, self.order, self.cell_start, g.origin, g.cell, g.split, g.nx, g.ny, g.nz,
                 self.three_d, self.h_list, p.movable, self.fluid_before, chunk, owner, threads, listed)
        while True:
            pair_offsets(self.pair_count, PAIR_SLACK[self.dim], self.pair_start)
            if self.pairs.size < self.pair_start[-1]:
                self.pairs = None  # the sweep rewrites every list: free the old ones first
                self.pairs = np.zeros(int(1.02 * self.pair_start[-1]), np.int32)
            if fill_pairs(*sweep, self.pair_start, self.pairs, self.pair_count) == 0:
                return

    def reorder(self, particles, fields) -> None:
        """Every per-particle array in the counting sort's order. Each is gathered into a buffer
        of its shape and dtype and the old array becomes the next buffer; the fields that are
        dead at the sort (effects.SORT_BUFFERS) serve as buffers, so the sort needs extra memory
        only for the integer and boolean arrays."""
        from sph_core.effects import READ_AFTER_SORT, SORT_BUFFERS
        from sph_core.particles import STATE as PARTICLE_STATE
        from sph_core.physics.declare import CARRIED
        p = particles
        spec = lambda a: (a.dtype.str, a.shape)  # noqa: E731
        pool: dict = {}
        for name in SORT_BUFFERS:
            a = fields.arrays[name]
            pool.setdefault(spec(a), []).append(a)
        for key, a in self.scratch.items():
            pool.setdefault(key, []).append(a)
        gathered = [(p, name) for name in PARTICLE_STATE] + [(self, "keys")]
        gathered += [(fields, name) for name in fields.names(CARRIED)] + [(self, "pair_count")]
        gathered += [(fields, name) for name in READ_AFTER_SORT if fields.arrays[name].size]
        for owner, name in gathered:
            a = fields.arrays[name] if owner is fields else getattr(owner, name)
            if a.shape[0] != p.n:
                continue
            bufs = pool.setdefault(spec(a), [])
            buf = bufs.pop() if bufs else np.empty_like(a)
            gather_rows(a, self.order, buf)
            if owner is fields:
                fields.set(name, buf)
            else:
                setattr(owner, name, buf)
            bufs.append(a)
        for name in SORT_BUFFERS:
            fields.set(name, pool[spec(fields.arrays[name])].pop())
        self.scratch = {key: bufs[0] for key, bufs in pool.items() if bufs}

    def lists(self):
        """The neighbour lists as the pair passes take them (interactions.PairLists)."""
        return PairLists(self.pair_start, self.pair_count, self.pairs, self.spread)

    def keep(self, keep: np.ndarray) -> None:
        """After particles were removed: the per-particle arrays of the rest."""
        self.keys = self.keys[keep]
        self.pair_count = self.pair_count[keep]
        self.order = np.zeros(self.keys.size, np.int32)  # the next sort's
        self.scratch.clear()

    def state(self) -> dict:
        return {name: getattr(self, name).copy() for name in STATE}

    def restore(self, state: dict, particles, steps: int) -> None:
        """The lists the saved run had (built at its pos_built when it had a skin)."""
        self.pos_built = EMPTY  # checkpoints from before the skin lack it: lists built afresh below
        for name in STATE:
            if name in state:
                setattr(self, name, state[name].copy())
        self.last_reorder = state.get("last_reorder", steps)
        if "keys" not in state:  # a checkpoint of several MPI ranks holds no lists: sort afresh
            g, n = self.grid, particles.n
            self.keys, self.order = np.zeros(n, np.int32), np.zeros(n, np.int32)
            cell_keys(particles.pos, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, self.keys)
            counting_sort(self.keys, self.n_cells, self.order, self.cell_start)
        restored = self.skin > 0.0 and self.pos_built.shape[0] == particles.n
        self.find_pairs(particles, self.pos_built if restored else None)
