"""The particle set, struct of arrays, built from a scene's blocks."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
from scipy.spatial import cKDTree

from sph_core import geometry
from sph_core.h5read import H5ReadError, listing, open_h5
from sph_core.physics.eos.tait import Tait
from sph_core.scene import Scene
from sph_core.schema import SceneError

# per-particle state that travels with a particle when the set is re-sorted by cell
STATE = ("pos", "vel", "rho", "mass", "mat", "group", "movable", "needs_acc", "ref", "ids")


@dataclass
class Particles:
    pos: np.ndarray  # (n, 3) position [m]; z = 0 in 2D
    vel: np.ndarray  # (n, 3) velocity [m/s]
    rho: np.ndarray  # (n,) density [kg/m^3]
    mass: np.ndarray  # (n,) [kg]
    mat: np.ndarray  # (n,) material index, int32
    group: np.ndarray  # (n,) wall group index, -1 for fluid, int32
    movable: np.ndarray  # (n,) bool, True for fluid
    needs_acc: np.ndarray  # (n,) bool, fluid and walls whose force is wanted
    ref: np.ndarray  # (n, 3) wall positions at zero pose
    ids: np.ndarray  # (n,) original index, int32 (the solver refuses 2^31 particles or more)

    @property
    def n(self) -> int:
        return self.rho.size


def block_positions(scene: Scene, b) -> np.ndarray:
    """Particle centres of block b at the scene's dx (3 columns)."""
    p, dx = b.params, scene.dx
    if b.kind == "box":
        return geometry.box(p["min"], p["max"], dx)
    if b.kind == "tank":
        thick = p["layers"] * dx
        if p["outer"] and not all(hi - lo > 2 * thick for lo, hi in zip(p["min"], p["max"])):
            raise SceneError(f"{scene.source}: {b.key}: outer = true: walls {p['layers']} x {dx:g} m thick "
                             f"leave no room inside [{p['min']}, {p['max']}]")
        return geometry.tank(p["min"], p["max"], dx, p["layers"], p["open_top"], p["outer"])
    if b.kind == "polygon":
        return geometry.polygon(p["vertices"], dx)
    if b.kind == "annulus":
        return geometry.annulus(p["center"], p["r_inner"], p["r_outer"], dx, p["length"])
    return hdf5_positions(scene, b)


def hdf5_positions(scene: Scene, b) -> np.ndarray:
    """Particle centres of an hdf5 block (3 columns): its dataset of (n, dim) finite numbers in
    its file, relative to the scene file."""
    p = b.params
    path = Path(scene.source).parent / p["file"]

    def fail(key: str, why: str) -> SceneError:
        return SceneError(f"{scene.source}: {b.key}.{key} = {p[key]!r}: {why}")

    try:
        with open_h5(path, "particle file") as h:
            a = _positions(h, p["dataset"], scene.dim, fail)
    except H5ReadError as e:
        raise fail("file", f"cannot read {e}") from None
    bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
    if bad.size:
        raise fail("dataset", f"{bad.size} row(s) hold nan or inf, the first row {int(bad[0])}")
    out = np.zeros((a.shape[0], 3))
    out[:, : scene.dim] = a
    return out


def _positions(h: h5py.File, name: str, dim: int, fail) -> np.ndarray:
    if not name.strip("/"):
        raise fail("dataset", "names the file's root group: give a dataset, e.g. 'position'")
    obj = h.get(name)
    if obj is None:
        raise fail("file", f"{h.filename} has no dataset {name!r} ({listing(h)})")
    if not isinstance(obj, h5py.Dataset):
        raise fail("dataset", f"a group in {h.filename}, not a dataset ({listing(h)})")
    if obj.dtype.kind not in "iuf":
        raise fail("dataset", f"holds {obj.dtype} data, expected numbers")
    if obj.ndim != 2 or obj.shape[1] != dim:
        raise fail("dataset", f"expected shape (n, {dim}), got {obj.shape}")
    return np.asarray(obj, dtype=np.float64)


def build_particles(scene: Scene, rho0: np.ndarray, groups: list[str]) -> Particles:
    """Particles of all blocks at their materials' rho0, checked: inside the domain,
    fluid not overlapping walls."""
    pos, vel, mat, grp, blk = [], [], [], [], []
    for b in scene.blocks:
        p = block_positions(scene, b)
        if p.shape[0] == 0:
            raise SceneError(f"{scene.source}: {b.key}: block holds no particle at dx = {scene.dx}")
        lo, hi = (np.asarray(v) for v in scene.domain)
        outside = np.any((p[:, : scene.dim] < lo) | (p[:, : scene.dim] > hi), axis=1)
        if outside.any():
            q = p[np.argmax(outside), : scene.dim]
            raise SceneError(f"{scene.source}: {b.key}: {int(outside.sum())} particle(s) outside "
                             f"the domain, e.g. at {q.round(6).tolist()} (domain {lo.tolist()} to {hi.tolist()})")
        pos.append(p)
        vel.append(np.tile(b.velocity, (p.shape[0], 1)))
        mat.append(np.full(p.shape[0], scene.material_index(b.material), np.int32))
        grp.append(np.full(p.shape[0], -1 if b.wall is None else groups.index(b.wall), np.int32))
        blk.append(np.full(p.shape[0], len(blk), np.int32))
    pos, vel, mat, grp, blk = (np.concatenate(a) for a in (pos, vel, mat, grp, blk))
    fluid = grp < 0
    _check_overlap(scene, pos, blk)
    if scene.perturb > 0.0:  # [scene] perturb: an ensemble member's start, seeded
        rng = np.random.default_rng(scene.perturb_seed)
        pos[fluid, : scene.dim] += rng.uniform(-1.0, 1.0, (int(fluid.sum()), scene.dim)) * scene.perturb * scene.dx
    rho = rho0[mat].astype(np.float64)
    n = rho.size
    return Particles(pos=pos, vel=vel, rho=rho, mass=rho * scene.dx ** scene.dim, mat=mat, group=grp, movable=fluid.copy(),
                     needs_acc=fluid.copy(), ref=pos.copy(), ids=np.arange(n, dtype=np.int32))


def wall_groups(scene: Scene) -> list[str]:
    """The scene's wall groups in order of first use."""
    return list(dict.fromkeys(b.wall for b in scene.blocks if b.wall is not None))


def scene_particles(scene: Scene) -> Particles:
    """build_particles of the scene at its materials' rho0."""
    return build_particles(scene, np.array([m.rho0 for m in scene.materials]), wall_groups(scene))


def init_hydrostatic(p: Particles, eos: Tait, level: float, g: float, dim: int, dx: float) -> None:
    """Densities below the free-surface `level` from the hydrostatic pressure
    rho0 |g| depth through the inverse of eq. 10; masses keep the volume dx^dim."""
    depth = np.maximum(level - p.pos[:, dim - 1], 0.0)
    rho0 = eos.rho0[p.mat]
    p.rho[:] = rho0 * (rho0 * abs(g) * depth / eos.p0[p.mat] + 1.0) ** (1.0 / eos.gamma)
    p.mass[:] = p.rho * dx ** dim


def layered_hydrostatic(p: Particles, eos: Tait, level: float, g: float, dim: int, dx: float) -> None:
    """Hydrostatic densities of fluid particles under `level` when layers of different
    rho0 are stacked (water over soil): p_i = |g| integral of rho0 from z_i up to the level
    along the particle's column (columns: horizontal offsets from the leftmost particle,
    rounded to dx), each particle holding rho0 of its material over its dx; eq. 10
    inverted as in init_hydrostatic, which this equals for one material."""
    fluid = np.flatnonzero(p.group < 0)
    z = p.pos[fluid, dim - 1]
    xh = p.pos[fluid, : dim - 1]
    col = np.round((xh - xh.min(axis=0)) / dx).astype(np.int64)
    key = col[:, 0] if dim == 2 else col[:, 0] * (1 << 31) + col[:, 1]
    order = np.lexsort((-z, key))  # by column, top first
    k, zs = key[order], z[order]
    rho0 = eos.rho0[p.mat[fluid]][order]
    new_col = np.r_[True, k[1:] != k[:-1]]
    above = np.cumsum(rho0 * dx) - rho0 * dx  # sum of the particles above, within a column
    start = np.maximum.accumulate(np.where(new_col, np.arange(k.size), 0))
    above -= above[start]
    top_gap = np.maximum(level - (zs[start] + 0.5 * dx), 0.0) * rho0[start]
    pres = abs(g) * (above + 0.5 * dx * rho0 + top_gap)
    pres[zs > level] = 0.0
    idx = fluid[order]
    mat = p.mat[idx]
    p.rho[idx] = eos.rho0[mat] * (pres / eos.p0[mat] + 1.0) ** (1.0 / eos.gamma)
    p.mass[idx] = p.rho[idx] * dx ** dim


def hydrostatic_start(p: Particles, eos: Tait, scene, gz: float) -> None:
    """The scene's [initial] hydrostatic_level: one material's densities, or stacked layers'."""
    init_hydrostatic(p, eos, scene.hydrostatic_level, gz, scene.dim, scene.dx)
    if np.unique(eos.rho0[p.mat[p.group < 0]]).size > 1:  # e.g. water and soil
        layered_hydrostatic(p, eos, scene.hydrostatic_level, gz, scene.dim, scene.dx)


def _check_overlap(scene: Scene, pos: np.ndarray, blk: np.ndarray) -> None:
    """Fluid particles closer than half a spacing to a wall particle overlap the wall."""
    is_wall = np.array([b.wall is not None for b in scene.blocks])[blk]
    if not is_wall.any():
        return
    tree = cKDTree(pos[is_wall])
    d, j = tree.query(pos[~is_wall], distance_upper_bound=0.5 * scene.dx)
    hits = np.isfinite(d)
    if hits.any():
        k = np.argmax(hits)
        fluid_block = scene.blocks[blk[~is_wall][k]].key
        wall_block = scene.blocks[blk[is_wall][j[k]]].key
        q = pos[~is_wall][k, : scene.dim]
        raise SceneError(f"{scene.source}: {fluid_block}: {int(hits.sum())} fluid particle(s) overlap "
                         f"wall block {wall_block} (closer than dx/2), e.g. at {q.round(6).tolist()}")
