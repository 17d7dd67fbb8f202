"""Monitors sampled during a run: kinetic energy, peak speed, time step, and the
scene's own probes (extent of a material, SPH-interpolated pressure at a point, the
free-surface level above a point, the bed level of a soil at a point (sph_core.levels, for the
soil material alone) and its scour: the depth of the bed below its level at the start, positive
where eroded). Where a point had a bed at the start and it is eroded down to the fixed floor
(sph_core.levels: nan), the bed level is the floor's top (levels.floor_level at the start) and
the scour the depth to the floor, the deepest it can read."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from numba import njit

from sph_core.kernel import w
from sph_core.levels import at_floor, floor_top, level_points, lowest, near_line


@njit(cache=True)
def extent_max(pos, mat, group, axis, material, lo, hi):
    """Largest coordinate `axis` of fluid particles of `material` (-1: any) inside
    the box [lo, hi]; -inf when there is none."""
    best = -math.inf
    for i in range(group.size):
        if group[i] >= 0 or (material >= 0 and mat[i] != material):
            continue
        inside = True
        for c in range(lo.size):
            if pos[i, c] < lo[c] or pos[i, c] > hi[c]:
                inside = False
        if inside and pos[i, axis] > best:
            best = pos[i, axis]
    return best


@njit(cache=True)
def shepard_sums(pos, value, mass, rho, group, mat, material, point, h, sigma):
    """(sum_j f_j W_j V_j, sum_j W_j V_j) over fluid particles at `point`: their ratio is the
    Shepard-normalised SPH interpolation (nan when no fluid particle is within h)."""
    num = 0.0
    den = 0.0
    for i in range(group.size):
        if group[i] >= 0 or (material >= 0 and mat[i] != material):
            continue
        r2 = 0.0
        for c in range(point.size):
            r2 += (pos[i, c] - point[c]) ** 2
        if r2 >= h * h:
            continue
        wv = w(math.sqrt(r2), h, sigma) * mass[i] / rho[i]
        num += value[i] * wv
        den += wv
    return num, den


@njit(cache=True)
def fluid_energy(vel, mass, group):
    """(kinetic energy [J or J/m in 2D], max speed [m/s]) of the fluid particles."""
    ke = 0.0
    vmax = 0.0
    for i in range(group.size):
        if group[i] >= 0:
            continue
        v2 = vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2
        ke += 0.5 * mass[i] * v2
        vmax = max(vmax, v2)
    return ke, math.sqrt(vmax)


LEVEL_STEP = 0.25  # scan step of the surface and bed levels, in particle spacings
UNITS = {"extent": "m", "surface": "m", "bed": "m", "scour": "m", "pressure": "Pa"}  # of each monitor kind's value


class Monitors:
    """Evaluates the standard monitors and a scene's [[monitors]] on a solver. On several MPI
    ranks every rank calls it at once and gets the same values: sums and extremes are reduced
    over the ranks, and a level is found on rank 0 from the particles near its vertical line."""

    def __init__(self, solver):
        from sph_core.distributed.ranks import World

        self.solver = solver
        self.world = World(None if solver.halo is None else solver.halo.comm)
        s = solver.scene
        self.specs = []
        for m in s.monitors:
            mat = -1 if m.material is None else s.material_index(m.material)
            if m.kind == "extent":
                lo, hi = m.region if m.region else ((-math.inf,) * s.dim, (math.inf,) * s.dim)
                self.specs.append((m.name, m.kind, mat, m.axis, np.array(lo), np.array(hi)))
            else:
                self.specs.append((m.name, m.kind, mat, np.array(m.point)))
        # when the monitors are made (the run's start): bed and scour monitor -> bed level,
        # their soil material -> the floor's top under it
        beds = [spec for spec in self.specs if spec[1] in ("bed", "scour")]
        self.bed0 = {spec[0]: self._column(spec) for spec in beds}
        self.floor = {spec[2]: floor_top(self._lowest(self._select(spec[2])), s.dx) for spec in beds}

    def _owned(self):
        """The particle arrays' owned rows (all of them on one rank): views."""
        p, n = self.solver.particles, self.solver.owned()
        return SimpleNamespace(**{name: getattr(p, name)[:n] for name in ("pos", "vel", "mass", "rho", "mat", "group")})

    def _select(self, mat: int) -> np.ndarray:
        """Mobile owned particles of material mat (any when mat < 0)."""
        p = self._owned()
        select = p.group < 0
        if mat >= 0:
            select &= p.mat == mat
        return select

    def _lowest(self, select: np.ndarray) -> float:
        """Lowest centre of the selected owned particles over all ranks (inf where there is none)."""
        return self.world.min(lowest(self._owned().pos, select, self.solver.dim - 1))

    def _column(self, spec) -> float:
        """Top of the spec's material (any fluid when none) above its point (sph_core.levels):
        for a soil its bed, where a few grains thrown up into the water do not count; nan where
        there is none (for a soil: no column standing on the floor). Found on rank 0 from the
        particles within h of the vertical line, the whole set's lowest as the floor."""
        s, (_, kind, mat, point) = self.solver, spec
        p, select, on_floor = self._owned(), self._select(mat), kind != "surface"
        near = near_line(p.pos, select, point, s.h)
        bottom = self._lowest(select) if on_floor else math.nan
        pos, vol = self.world.gather_rows(p.pos[near]), self.world.gather_rows(p.mass[near] / p.rho[near])
        level = None
        if self.world.root:
            level = float(level_points(pos, vol, np.ones(len(pos), np.bool_), point, s.dim, s.h, s.kernel.sigma,
                                       LEVEL_STEP * s.scene.dx, on_floor=on_floor, bottom=bottom)[0])
        return self.world.first(level)

    def _level(self, spec) -> float:
        """_column(), but the floor's top (at the start) where sph_core.levels.at_floor says the
        bed is the floor's."""
        level = self._column(spec)
        if spec[0] in self.bed0 and at_floor(level, self.bed0[spec[0]], self.floor[spec[2]]):
            return self.floor[spec[2]]
        return level

    def units(self) -> dict:
        """Unit of each value that values() returns, and of time."""
        energy = "J" if self.solver.dim == 3 else "J/m"
        return {"time": "s", "kinetic_energy": energy, "max_speed": "m/s", "dt": "s", "steps": "",
                **{spec[0]: UNITS[spec[1]] for spec in self.specs}}

    def values(self, dt: float) -> dict:
        s, p = self.solver, self._owned()
        ke, vmax = fluid_energy(p.vel, p.mass, p.group)
        out = {"kinetic_energy": self.world.sum(ke), "max_speed": self.world.max(vmax), "dt": dt,
               "steps": float(s.steps)}
        out.update(self.scene_values())
        return out

    def scene_values(self) -> dict:
        """The scene's [[monitors]] by name."""
        s, p = self.solver, self._owned()
        out = {}
        pressure = None
        for spec in self.specs:
            if spec[1] == "extent":
                _, _, mat, axis, lo, hi = spec
                out[spec[0]] = self.world.max(extent_max(p.pos, p.mat, p.group, axis, mat, lo, hi))
            elif spec[1] in ("surface", "bed"):
                out[spec[0]] = self._level(spec)
            elif spec[1] == "scour":
                out[spec[0]] = self.bed0[spec[0]] - self._level(spec)
            else:
                if pressure is None:
                    pressure = s.pressure()[: s.owned()]
                _, _, mat, point = spec
                num, den = shepard_sums(p.pos, pressure, p.mass, p.rho, p.group, p.mat, mat, point, s.h,
                                        s.kernel.sigma)
                num, den = self.world.sum(num), self.world.sum(den)
                out[spec[0]] = num / den if den > 0.0 else math.nan
        return out
