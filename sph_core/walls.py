"""Wall particles (seed sec. 2.6): flagged, moved only by their group's prescribed
rigid motion, and otherwise taking part in density, pressure and shear like fluid.

A group's motion is a pose (displacement of its pivot and a rotation about it) and a
velocity (translation U of the pivot and angular velocity omega). Particles sit at
x = pivot0 + d + R (x_ref - pivot0) and move with v = U + omega x (x - pivot).
The velocity may be a function of time or set from outside between steps; the pose
is integrated from it exactly over each step, or set directly.

Two wall models ([boundary] walls in a scene):
- "dynamic", the seed's: wall particles evolve their density by eq. 2 (clamped at
  rho0) and enter eq. 7 like any particle. Their pressure repels fluid across a gap
  of one to two spacings, and their truncated support shows spurious shear: Couette
  case 2 misses the analytic profile by 0.11.
- "generalised" (default; Adami, Hu & Adams 2012): wall pressure extrapolated from
  the fluid with the hydrostatic and centripetal correction, no-slip velocities
  mirrored about the wall's rigid motion for the strain rate, and wall particles
  carrying the fluid's strain (physics/walls/generalised.py).
WallGroups holds the groups' motions, poses and forces for the solver.
"""
import math

import numpy as np
from numba import njit, prange

from sph_core.physics.walls.generalised import GroupMotion
from sph_core.scene import WallMotion


@njit(cache=True)
def rotation_increment(omega, dt, rot):
    """rot <- R(omega dt) rot, with R from Rodrigues' formula (omega a 3-vector). The product is
    copied back element by element: a whole-array assignment makes numba compile its
    shape-mismatch message, seconds of a cold start. (Written out in full, the product rounds
    differently, and the 20-period flap-paddle test's last energy peaks spread 7 % instead of 1 %.)"""
    wx, wy, wz = omega[0] * dt, omega[1] * dt, omega[2] * dt
    th = math.sqrt(wx * wx + wy * wy + wz * wz)
    if th == 0.0:
        return
    kx, ky, kz = wx / th, wy / th, wz / th
    s, c = math.sin(th), math.cos(th)
    t = 1.0 - c
    r = np.empty((3, 3))
    r[0, 0] = c + kx * kx * t
    r[0, 1] = kx * ky * t - kz * s
    r[0, 2] = kx * kz * t + ky * s
    r[1, 0] = ky * kx * t + kz * s
    r[1, 1] = c + ky * ky * t
    r[1, 2] = ky * kz * t - kx * s
    r[2, 0] = kz * kx * t - ky * s
    r[2, 1] = kz * ky * t + kx * s
    r[2, 2] = c + kz * kz * t
    product = r @ rot
    for row in range(3):
        for col in range(3):
            rot[row, col] = product[row, col]


@njit(cache=True, parallel=True)
def place_walls(pos, vel, ref, group, moving, pivot0, disp, rot, velocity, omega):
    """Positions and velocities of the particles of moving groups from their pose."""
    for i in prange(group.size):
        g = group[i]
        if g < 0 or not moving[g]:
            continue
        px = pivot0[g, 0] + disp[g, 0]
        py = pivot0[g, 1] + disp[g, 1]
        pz = pivot0[g, 2] + disp[g, 2]
        lx = ref[i, 0] - pivot0[g, 0]
        ly = ref[i, 1] - pivot0[g, 1]
        lz = ref[i, 2] - pivot0[g, 2]
        x = px + rot[g, 0, 0] * lx + rot[g, 0, 1] * ly + rot[g, 0, 2] * lz
        y = py + rot[g, 1, 0] * lx + rot[g, 1, 1] * ly + rot[g, 1, 2] * lz
        z = pz + rot[g, 2, 0] * lx + rot[g, 2, 1] * ly + rot[g, 2, 2] * lz
        pos[i, 0], pos[i, 1], pos[i, 2] = x, y, z
        ox, oy, oz = omega[g, 0], omega[g, 1], omega[g, 2]
        dx, dy, dz = x - px, y - py, z - pz
        vel[i, 0] = velocity[g, 0] + oy * dz - oz * dy
        vel[i, 1] = velocity[g, 1] + oz * dx - ox * dz
        vel[i, 2] = velocity[g, 2] + ox * dy - oy * dx


@njit(cache=True)
def group_force(acc, mass, group, n_groups, pos, pivot0, disp, force, moment):
    """Force and moment about the current pivot that the surrounding particles
    exert on each wall group: the sum of m_i a_i over its particles (pair forces
    between two particles of one group cancel)."""
    force[:, :] = 0.0
    moment[:, :] = 0.0
    for i in range(group.size):
        g = group[i]
        if g < 0:
            continue
        fx, fy, fz = mass[i] * acc[i, 0], mass[i] * acc[i, 1], mass[i] * acc[i, 2]
        force[g, 0] += fx
        force[g, 1] += fy
        force[g, 2] += fz
        dx = pos[i, 0] - pivot0[g, 0] - disp[g, 0]
        dy = pos[i, 1] - pivot0[g, 1] - disp[g, 1]
        dz = pos[i, 2] - pivot0[g, 2] - disp[g, 2]
        moment[g, 0] += dy * fz - dz * fy
        moment[g, 1] += dz * fx - dx * fz
        moment[g, 2] += dx * fy - dy * fx


def motion_at(m: WallMotion, t: float):
    """(translation velocity, angular velocity) of a prescribed motion at time t."""
    if m.kind == "table":
        v = [np.interp(t, m.times, [x[c] for x in m.velocities]) for c in range(3)]
        o = [np.interp(t, m.times, [x[c] for x in m.omegas]) for c in range(3)]
        return np.array(v), np.array(o)
    return np.array(m.velocity), np.array(m.omega)


# the state save_state keeps
STATE = ("disp", "rot", "group_velocity", "group_omega", "moving")


class WallGroups:
    """The scene's wall groups: prescribed or external motions, poses (pivot displacement and
    rotation) integrated over each step, and the forces the fluid exerts on them."""

    def __init__(self, scene, names: list[str]):
        self.names = names
        self.dim = scene.dim
        g = len(names)
        self.motions = {m.group: m for m in scene.walls}
        fixed = lambda n: self.motions.get(n, WallMotion(n, "fixed"))  # noqa: E731
        self.moving = np.array([fixed(n).kind != "fixed" for n in names], dtype=np.bool_)
        self.pivot0 = np.array([fixed(n).pivot for n in names], dtype=np.float64).reshape(g, 3)
        self.disp = np.zeros((g, 3))
        self.rot = np.tile(np.eye(3), (g, 1, 1))
        self.group_velocity = np.zeros((g, 3))
        self.group_omega = np.zeros((g, 3))
        for k, name in enumerate(names):
            m = self.motions.get(name)
            if m is not None and m.kind in ("constant", "table"):
                self.group_velocity[k], self.group_omega[k] = motion_at(m, 0.0)

    def index(self, name: str) -> int:
        if name not in self.names:
            raise KeyError(f"no wall group {name!r} (groups: {self.names})")
        return self.names.index(name)

    def motion(self):
        """The groups' rigid motion as the wall passes take it."""
        return GroupMotion(self.group_velocity, self.group_omega, self.pivot0 + self.disp)

    def set_motion(self, name: str, velocity=None, omega=None) -> None:
        """Velocity of the group's pivot [m/s] and angular velocity [rad/s] (a number about z
        in 2D), held until set again."""
        k = self.index(name)
        self.moving[k] = True
        if velocity is not None:
            self.group_velocity[k, : self.dim] = velocity
        if omega is not None:
            if self.dim == 2:
                self.group_omega[k] = (0.0, 0.0, float(np.atleast_1d(omega)[0]))
            else:
                self.group_omega[k] = omega

    def set_velocities(self, t: float) -> None:
        """Prescribed motions at time t; external ones keep what was set."""
        for k, name in enumerate(self.names):
            m = self.motions.get(name)
            if self.moving[k] and m is not None and m.kind in ("constant", "table"):
                self.group_velocity[k], self.group_omega[k] = motion_at(m, t)

    def move(self, dt: float) -> None:
        """Advance every moving group's pose by dt with its current velocities."""
        for k in np.flatnonzero(self.moving):
            self.disp[k] += self.group_velocity[k] * dt
            rotation_increment(np.ascontiguousarray(self.group_omega[k]), dt, self.rot[k])

    def place(self, p) -> None:
        """Positions and velocities of the moving groups' particles from their poses."""
        place_walls(p.pos, p.vel, p.ref, p.group, self.moving, self.pivot0,
                    self.disp, self.rot, self.group_velocity, self.group_omega)

    def forces(self, acc, p):
        """(force, moment) per group, (groups, 3) each (exact for groups with needs_acc)."""
        f = np.zeros((len(self.names), 3))
        m = np.zeros((len(self.names), 3))
        group_force(acc, p.mass, p.group, len(self.names), p.pos, self.pivot0, self.disp, f, m)
        return f, m

    def state(self) -> dict:
        return {name: getattr(self, name).copy() for name in STATE}

    def restore(self, state: dict) -> None:
        for name in STATE:
            if name in state:
                setattr(self, name, state[name].copy())
