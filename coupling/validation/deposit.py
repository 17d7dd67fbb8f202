"""What a collapse's deposit measures, beside its farthest particle (issue #26): the distance
within which a share of its volume lies, its thickness profile and its edge. A particle is a
parcel of dx^dim sand, so one parcel left ahead of the deposit moves the farthest particle by a
distance that scales with dx; these measures do not count it more than its volume.
"""
from __future__ import annotations

import math

import numpy as np

EDGE_THICKNESS = 0.01  # the deposit's edge: where it is thinner than this share of the column's height
VOLUME_SHARES = (0.95, 0.99)  # the deposit's extents reported: the distance within which these shares lie


def distances(pos: np.ndarray, dim: int) -> np.ndarray:
    """Each sand particle's runout distance: from the back wall x = 0 (dim 2), from the axis
    x = y = 0 (dim 3)."""
    return pos[:, 0] if dim == 2 else np.hypot(pos[:, 0], pos[:, 1])


def volume_extent(r: np.ndarray, share: float) -> float:
    """The distance within which `share` of the deposit's volume lies (equal particle volumes).
    Unlike the farthest particle, one parcel of dx^dim sand left ahead of the deposit does
    not move it by a distance that scales with dx."""
    return float(np.quantile(r, share))


def thickness(r: np.ndarray, dx: float, dim: int, width: float) -> tuple[np.ndarray, np.ndarray]:
    """The deposit's mean thickness on bins `width` wide from r = 0: each particle's volume
    dx^dim over the bin's floor area (a strip of unit width in 2D, an annulus in 3D).
    Returns (the bins' inner distances, thicknesses)."""
    counts = np.bincount(np.floor(np.maximum(r, 0.0) / width).astype(np.int64))
    inner = np.arange(len(counts)) * width
    if dim == 2:
        return inner, counts * dx ** 2 / width
    return inner, counts * dx ** 3 / (np.pi * ((inner + width) ** 2 - inner ** 2))


def edge(r: np.ndarray, dx: float, dim: int, height: float, width: float) -> float:
    """The deposit's edge: where its thickness (thickness(), on bins max(dx, width) wide, at
    their centres, linear between them) falls below EDGE_THICKNESS of the column's height for
    the last time. A fixed width keeps the measure the same at every dx finer than it."""
    w = max(dx, width)
    inner, h = thickness(r, dx, dim, w)
    centres = inner + 0.5 * w
    thick = np.flatnonzero(h >= EDGE_THICKNESS * height)
    if not len(thick):
        return math.nan
    k = thick.max()
    if k + 1 == len(h):
        return float(inner[k] + w)
    return float(np.interp(EDGE_THICKNESS * height, [h[k + 1], h[k]], [centres[k + 1], centres[k]]))


def measures(pos: np.ndarray, dx: float, dim: int, height: float, width: float) -> dict:
    """The extents of VOLUME_SHARES (extent_95_m, ...) and the edge (edge_m) of the sand at
    `pos` (positions, dx apart), from a column `height` high; edge bins `width` wide."""
    r = distances(pos, dim)
    return {**{f"extent_{round(100 * q)}_m": volume_extent(r, q) for q in VOLUME_SHARES},
            "edge_m": edge(r, dx, dim, height, width)}
