"""The level of a material's top above horizontal points: the free surface of the water, the bed
of a soil.

Method: along the vertical line through a point, the kernel-summed volume fraction of the
material's particles, phi(z) = sum_j V_j W(|x - x_j|, h) (eq. 1, V_j = m_j / rho_j), is scanned
upwards in steps dz from the lowest particle within h of the line; the level is where phi first
falls below 1/2 after having reached it (the top of the material's continuous column), linearly
interpolated between scan levels. Under a flat top of a regular lattice phi = 1/2 at the
lattice's geometric top (half a spacing above the top particles). nan where phi never reaches
1/2 (no column of the material there). A bed (on_floor) must stand on the floor: its column
starts within 2 h of the material's lowest level anywhere in the domain (a bed on a flat,
fixed floor), else the level is nan: eroded down to the floor. floor_level() gives that floor's
top, for a probe that reads the depth it scoured down to (sph_core.monitors).

Resolution: the level is accurate to about dz + dx/4 where the top is flat on the scale of the
kernel support h = 2.4 dx; it is blurred over h, so a pit or mound narrower than about 2 h reads
shallower than it is. Grains and clumps lifted into the water above the column do not count
(a lone particle cannot reach phi = 1/2 anyway: V W(0) = 0.32 in 2D, 0.18 in 3D); a clump
resting on the column, or closer to it than about dx, is read as part of it.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from sph_core.kernel import w
from sph_core.neighbours import counting_sort

THRESHOLD = 0.5  # volume fraction at the material's top [-]


@njit(cache=True)
def _column_bins(pos, select, up, lo, cell, nx, ny):
    """Selected particles sorted by horizontal cell of edge `cell`: (order, start), the
    particles of cell c being order[start[c]:start[c + 1]] (neighbours.counting_sort)."""
    idx = np.nonzero(select)[0]
    keys = np.empty(idx.size, np.int64)
    for k in range(idx.size):
        i = idx[k]
        cx = min(max(int((pos[i, 0] - lo[0]) / cell), 0), nx - 1)
        cy = min(max(int((pos[i, 1] - lo[1]) / cell), 0), ny - 1) if up == 2 else 0
        keys[k] = cx + nx * cy
    order = np.empty(idx.size, np.int64)
    start = np.zeros(nx * ny + 1, np.int64)
    counting_sort(keys, nx * ny, order, start)
    return idx[order], start


@njit(cache=True)
def _level(pos, vol, points, p, up, order, start, lo, nx, ny, h, sigma, dz, z_floor):
    """The level above points[p] (columns binned in cells of edge h), or nan where phi never
    reaches the threshold (or, with a finite z_floor, does not within 2 h above z_floor)."""
    cx = min(max(int((points[p, 0] - lo[0]) / h), 0), nx - 1)
    cy = min(max(int((points[p, 1] - lo[1]) / h), 0), ny - 1) if up == 2 else 0
    m = 0
    for jy in range(max(cy - 1, 0), min(cy + 2, ny)):
        for jx in range(max(cx - 1, 0), min(cx + 2, nx)):
            m += start[jx + nx * jy + 1] - start[jx + nx * jy]
    cand = np.empty(m, np.int64)
    r2 = np.empty(m)  # horizontal distance squared
    m = 0
    for jy in range(max(cy - 1, 0), min(cy + 2, ny)):
        for jx in range(max(cx - 1, 0), min(cx + 2, nx)):
            c = jx + nx * jy
            for k in range(start[c], start[c + 1]):
                i = order[k]
                d2 = 0.0
                for a in range(up):
                    d2 += (pos[i, a] - points[p, a]) ** 2
                if d2 < h * h:
                    cand[m] = i
                    r2[m] = d2
                    m += 1
    if m == 0:
        return math.nan
    zc = np.empty(m)
    for k in range(m):
        zc[k] = pos[cand[k], up]
    z_low, z_high = zc.min(), zc.max()
    nz = int((z_high - z_low) / h) + 1
    bins = np.empty(m, np.int64)  # the candidates binned by height in slabs of h (no argsort to compile)
    for k in range(m):
        bins[k] = int((zc[k] - z_low) / h)
    by_z = np.empty(m, np.int64)
    slab = np.zeros(nz + 1, np.int64)
    counting_sort(bins, nz, by_z, slab)
    z = z_low if math.isnan(z_floor) else z_floor
    z_end = z_high + h
    z_enter = z + 2.0 * h if not math.isnan(z_floor) else math.inf
    inside = False
    prev_z = z
    prev_s = 0.0
    while z <= z_end:
        s = 0.0
        b = int(math.floor((z - z_low) / h))  # the slabs within h of z: b - 1, b, b + 1
        for c in range(max(b - 1, 0), min(b + 2, nz)):
            for k in range(slab[c], slab[c + 1]):
                j = by_z[k]
                dzj = zc[j] - z
                d2 = r2[j] + dzj * dzj
                if d2 < h * h:
                    s += w(math.sqrt(d2), h, sigma) * vol[cand[j]]
        if inside and s < THRESHOLD:
            return prev_z + (z - prev_z) * (prev_s - THRESHOLD) / (prev_s - s)
        inside = inside or s >= THRESHOLD
        if not inside and z > z_enter:
            return math.nan  # no column standing on the floor: eroded down to it
        prev_z, prev_s = z, s
        z += dz
    return math.nan


@njit(cache=True)
def levels(pos, vol, select, points, h, sigma, dz, on_floor, bottom):
    """Level of the selected particles' top above each horizontal point (points: (m, dim - 1),
    the vertical axis is the last of pos's first dim columns); nan where there is none. With
    on_floor (a bed), the column must stand on the material's lowest level anywhere (bottom, or
    the selected particles' lowest where it is nan): a clump above a spot eroded down to the
    floor is no bed."""
    up = points.shape[1]
    lo = np.full(2, np.inf)
    hi = np.full(2, -np.inf)
    lowest_selected = np.inf
    for i in range(pos.shape[0]):
        if select[i]:
            lowest_selected = min(lowest_selected, pos[i, up])
            for a in range(up):
                lo[a] = min(lo[a], pos[i, a])
                hi[a] = max(hi[a], pos[i, a])
    z_floor = (lowest_selected if math.isnan(bottom) else bottom) if on_floor else np.nan
    out = np.full(points.shape[0], np.nan)
    if not lo[0] <= hi[0]:
        return out  # nothing selected
    nx = max(1, int((hi[0] - lo[0]) / h) + 1)
    ny = max(1, int((hi[1] - lo[1]) / h) + 1) if up == 2 else 1
    order, start = _column_bins(pos, select, up, lo, h, nx, ny)
    for p in range(points.shape[0]):  # a few probes, or one profile: a parallel loop compiles for seconds
        out[p] = _level(pos, vol, points, p, up, order, start, lo, nx, ny, h, sigma, dz, z_floor)
    return out


@njit(cache=True)
def lowest(pos, select, up):
    """Lowest coordinate `up` of the selected particles; inf when none is selected."""
    bottom = math.inf
    for i in range(pos.shape[0]):
        if select[i] and pos[i, up] < bottom:
            bottom = pos[i, up]
    return bottom


@njit(cache=True)
def near_line(pos, select, point, h):
    """The selected particles within h of the vertical line through the horizontal point: the
    only ones a level there reads (levels())."""
    near = np.zeros(select.size, np.bool_)
    for i in range(select.size):
        if select[i]:
            d2 = 0.0
            for a in range(point.size):
                d2 += (pos[i, a] - point[a]) ** 2
            near[i] = d2 < h * h
    return near


def floor_level(pos, select, dim: int, dx: float) -> float:
    """Top of the fixed floor under a bed of the selected particles (floor_top of their lowest)."""
    return floor_top(lowest(np.ascontiguousarray(pos, dtype=np.float64), np.ascontiguousarray(select, dtype=np.bool_),
                            dim - 1), dx)


def floor_top(bottom: float, dx: float) -> float:
    """Top of the fixed floor under a bed whose lowest particle centre is at bottom: half a
    spacing below it (a lattice of spacing dx resting on the floor); nan when there is none
    (bottom inf). The level of a bed eroded down to the floor (levels(): nan there)."""
    return bottom - 0.5 * dx if math.isfinite(bottom) else math.nan


def at_floor(level, level0, floor: float) -> np.ndarray:
    """Where a bed level is the floor's: a bed stood there at the start (level0 finite) and now
    there is none (eroded down to the floor: nan) or it reads below the floor's top (the kernel
    sum over a last sparse layer of grains; the fixed floor is the lowest a bed can be)."""
    level, level0 = np.asarray(level, dtype=np.float64), np.asarray(level0, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return np.isfinite(level0) & (np.isnan(level) | (level < floor))


def level_points(pos, vol, select, points, dim: int, h: float, sigma: float, dz: float,
                 on_floor: bool = False, bottom: float = math.nan) -> np.ndarray:
    """levels() for particle arrays of a dim-D run (pos: (n, >= dim); columns past dim are not
    read) and horizontal points (m, dim - 1) or one point, as contiguous arrays (no copy of
    arrays that already are)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, dim - 1)
    return levels(np.ascontiguousarray(pos, dtype=np.float64),
                  np.ascontiguousarray(vol, dtype=np.float64), np.ascontiguousarray(select, dtype=np.bool_),
                  np.ascontiguousarray(pts), float(h), float(sigma), float(dz), bool(on_floor), float(bottom))
