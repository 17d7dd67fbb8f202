"""Particle blocks: lattice positions for boxes, tanks, polygons, annuli and cylinders.

All generators return (n, 3) positions (z = 0 in 2D). Lattice points sit at cell
centres, lower + (i + 1/2) dx, so a box [0, a] holds round(a / dx) particles per row
and the fluid's volume is exactly the box's."""
import math

import numpy as np


def _axis_points(lo: float, hi: float, dx: float) -> np.ndarray:
    n = int(round((hi - lo) / dx))
    return lo + (np.arange(n) + 0.5) * dx


def _pad3(p: np.ndarray) -> np.ndarray:
    out = np.zeros((p.shape[0], 3))
    out[:, : p.shape[1]] = p
    return out


def box(lower, upper, dx: float) -> np.ndarray:
    """Filled box [lower, upper] (2 or 3 coordinates)."""
    axes = [_axis_points(lo, hi, dx) for lo, hi in zip(lower, upper)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return _pad3(np.stack([m.ravel() for m in mesh], axis=1))


def tank(lower, upper, dx: float, layers: int, open_top: bool = True, outer: bool = False) -> np.ndarray:
    """Walls `layers` particles thick around the inner box [lower, upper]: floor and
    sides (and lid unless open_top). The lattice continues the inner box's lattice. With
    `outer`, [lower, upper] are the walls' outer faces instead, fixed whatever dx: a hollow
    hull. Built slice by slice along x, so a large 3D tank never holds its interior's points."""
    dim = len(lower)
    lo = np.asarray(lower, float)
    hi = np.asarray(upper, float)
    if outer:
        lo, hi = lo + layers * dx, hi - layers * dx
        if open_top:
            hi[dim - 1] = upper[dim - 1]
    outer_lo = lo - layers * dx
    outer_hi = hi + layers * dx
    if open_top:
        outer_hi[dim - 1] = hi[dim - 1]
    axes = [_axis_points(a, b, dx) for a, b in zip(outer_lo, outer_hi)]
    rest = np.stack([m.ravel() for m in np.meshgrid(*axes[1:], indexing="ij")], axis=1)
    rest_inside = np.all((rest > lo[1:]) & (rest < hi[1:]), axis=1)
    slices = []
    for x in axes[0]:
        sel = rest if not lo[0] < x < hi[0] else rest[~rest_inside]
        slices.append(np.column_stack([np.full(len(sel), x), sel]))
    return _pad3(np.concatenate(slices))


def inside_polygon(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Even-odd rule with half-open edges, each evaluated from its lower end whatever the
    polygon's orientation: a point on an edge shared by two polygons belongs to exactly one."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(points.shape[0], dtype=bool)
    n = vertices.shape[0]
    for k in range(n):
        (x1, y1), (x2, y2) = vertices[k], vertices[(k + 1) % n]
        if y1 == y2:
            continue
        if (y1, x1) > (y2, x2):
            (x1, y1), (x2, y2) = (x2, y2), (x1, y1)
        crosses = (y1 > y) != (y2 > y)
        x_edge = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (x < x_edge)
    return inside


def polygon(vertices, dx: float) -> np.ndarray:
    """2D lattice points inside the polygon `vertices` ((m, 2), either orientation), on
    the global lattice (k + 1/2) dx, so polygons and boxes whose corners are multiples
    of dx tile without overlap."""
    v = np.asarray(vertices, float)
    lo = np.floor(v.min(axis=0) / dx) * dx
    hi = np.ceil(v.max(axis=0) / dx) * dx
    p = box(lo, hi, dx)
    return p[inside_polygon(p, v)]


def annulus(center, r_inner: float, r_outer: float, dx: float, length: float = 0.0) -> np.ndarray:
    """Concentric rings at radii r_inner + (k + 1/2) dx up to r_outer, each with
    round(2 pi r / dx) particles (a disk when r_inner = 0). In 3D (center with three
    coordinates) the rings are extruded along z over `length`."""
    radii = _axis_points(r_inner, r_outer, dx)
    rings = []
    for k, r in enumerate(radii):
        n = max(1, int(round(2.0 * math.pi * r / dx)))
        phi = (np.arange(n) + 0.5 * (k % 2)) * 2.0 * math.pi / n
        rings.append(np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1))
    ring = np.concatenate(rings) if rings else np.zeros((0, 2))
    c = np.asarray(center, float)
    if len(c) == 2:
        return _pad3(ring + c)
    zs = _axis_points(c[2], c[2] + length, dx)
    out = np.zeros((ring.shape[0] * zs.size, 3))
    out[:, :2] = np.tile(ring, (zs.size, 1)) + c[:2]
    out[:, 2] = np.repeat(zs, ring.shape[0])
    return out
