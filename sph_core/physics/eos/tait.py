"""Tait equation of state, seed eqs. 10-12 (Monaghan 1994, the seed's ref. 6).

p = p0 [(rho / rho0)^gamma - 1],  gamma p0 / rho0 = c^2,  c = v_max / M,
M = 0.1 (eq. 12: c = 10 v_max) unless a scene asks for less ([sound] mach), so
p0 = v_max^2 rho0 / (gamma M^2). Each material has its own rho0 and p0; all share c.
"""
from typing import NamedTuple

import numpy as np
from numba import njit

GAMMA = 7.0  # Tait exponent (seed sec. 2.3)
MACH = 0.1  # largest Mach number v_max / c (eq. 12: c = 10 v_max)


class Tait(NamedTuple):
    gamma: float
    rho0: np.ndarray  # (materials,) reference density [kg/m^3]
    p0: np.ndarray  # (materials,) reference pressure [Pa]
    c: float  # speed of sound [m/s]


def tait_for(rho0, v_max: float, gamma: float = GAMMA, mach: float = MACH) -> Tait:
    """The record of eqs. 11-12 for materials of reference densities rho0."""
    rho0 = np.asarray(rho0, dtype=np.float64)
    c = v_max / mach
    return Tait(gamma, rho0, c * c * rho0 / gamma, c)


@njit(cache=True)
def pressure(eos, rho, mat):
    """Eq. 10 for one particle of material mat."""
    return eos.p0[mat] * ((rho / eos.rho0[mat]) ** eos.gamma - 1.0)


@njit(cache=True)
def density(eos, p, mat):
    """Inverse of eq. 10: the density that gives pressure p."""
    return eos.rho0[mat] * (p / eos.p0[mat] + 1.0) ** (1.0 / eos.gamma)


def velocity_scale(scene, p, groups: list[str]) -> tuple[float, str]:
    """v_max of eq. 12 and where it came from: the scene's [sound] v_max, or the largest of the
    free-fall speed sqrt(2 g H), jet speeds, wall speeds and initial speeds (NOTES.md item 10)."""
    import math

    from sph_core.schema import SceneError

    if scene.v_max is not None:
        return scene.v_max, "scene [sound] v_max"
    cands = {}
    if "gravity" in scene.effects:
        g = math.sqrt(sum(x * x for x in scene.effects["gravity"]["g"]))
        z = p.pos[:, scene.dim - 1]
        cands["free fall sqrt(2 g H)"] = math.sqrt(2.0 * g * (z[p.group < 0].max() - z.min()))
    jets = [abs(x.speed) for x in scene.sources]
    if jets and max(jets) > 0:
        cands["jet speed"] = max(jets)
    speeds = np.linalg.norm(p.vel, axis=1)
    if speeds.max() > 0:
        cands["initial velocity"] = float(speeds.max())
    for m in scene.walls:
        if m.kind not in ("constant", "table"):
            continue
        sel = p.group == groups.index(m.group)
        r = np.linalg.norm(p.pos[sel] - np.array(m.pivot), axis=1).max()
        vs = [m.velocity] if m.kind == "constant" else list(m.velocities)
        ws = [m.omega] if m.kind == "constant" else list(m.omegas)
        u = max(np.linalg.norm(v) for v in vs) + max(np.linalg.norm(w) for w in ws) * r
        cands[f"wall {m.group} speed"] = float(u)
    cands = {k: v for k, v in cands.items() if v > 0}
    if not cands:
        raise SceneError(f"{scene.source}: sound.v_max: nothing sets a velocity scale (no gravity, "
                         "no moving wall, no initial velocity): give [sound] v_max")
    k = max(cands, key=cands.get)
    return cands[k], f"estimated: {k}"
