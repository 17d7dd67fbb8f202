"""Axisymmetric Couette flow between two coaxial cylinders (seed sec. 3.2).

R1 = 0.15 m, R2 = 1 m, mu = 1000 Pa s, rho = 1000 kg/m^3, dx = 0.025 m; the wall
cylinders (three rings of particles each) rotate as rigid wall groups. Case 1:
omega1 = omega2 = 10 rad/s (rigid rotation, no shear); case 2: omega1 = 0,
omega2 = 10 rad/s (NOTES.md item 8). Starting from rest, each runs 0.8 s, about
eleven viscous time scales (R2 - R1)^2 / (pi^2 nu); the normalised profile
(v - v(R1)) / (v(R2) - v(R1)) in radial bins of width dx is compared with
v = A r + B / r (../shared/reference/couette_axisymmetric_analytical.csv): the steady
profile, the mean of the snapshots over the last quarter of the run (every 0.02 s), and the
final one. The walls carry the fluid's stress extrapolated to them, and the particles are
shifted (see docs/validation.md, Couette). About a minute per case.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from coupling.report.bed import read_snapshot, snapshot_files
from coupling.validation.common import Stopwatch, pyplot, read_csv, save_figure
from sph_core.run import run_scene
from sph_core.scene import scene_from_dict
from sph_core.solver import Solver
from sph_core.scene import WALL_LAYERS

R1, R2 = 0.15, 1.0  # cylinder radii [m]
MU = 1000.0  # dynamic viscosity [Pa s]
DX = 0.025  # default particle spacing [m]
END = 0.8  # simulated time [s]
CASES = ((10.0, 10.0), (0.0, 10.0))  # (omega1, omega2) [rad/s]
SNAPSHOTS = 40  # over the run; the steady profile is the mean of the last quarter's


def analytic(r, w1, w2):
    """v_phi(r) = A r + B / r (Landau & Lifshitz par. 18; the seed's eq. 17 form)."""
    a = (w2 * R2 ** 2 - w1 * R1 ** 2) / (R2 ** 2 - R1 ** 2)
    b = (w1 - w2) * R1 ** 2 * R2 ** 2 / (R2 ** 2 - R1 ** 2)
    return a * r + b / r


def scene_dict(w1: float, w2: float, dx: float = DX, end_time: float = END) -> dict:
    t = WALL_LAYERS * dx
    walls = []
    for name, w in (("inner", w1), ("outer", w2)):
        walls.append({"name": name, "motion": "constant" if w else "fixed", "pivot": [0.0, 0.0],
                      **({"omega": w} if w else {})})
    return {
        "scene": {"name": "couette", "dim": 2, "dx": dx, "end_time": end_time},
        "domain": {"min": [-R2 - t - dx, -R2 - t - dx], "max": [R2 + t + dx, R2 + t + dx]},
        "materials": [{"name": "oil", "rho0": 1000.0, "viscosity": MU}],
        "blocks": [
            {"name": "fluid", "kind": "annulus", "material": "oil", "center": [0, 0], "r_inner": R1, "r_outer": R2},
            {"name": "inner", "kind": "annulus", "material": "oil", "wall": "inner", "center": [0, 0],
             "r_inner": max(R1 - t, 0.0), "r_outer": R1},
            {"name": "outer", "kind": "annulus", "material": "oil", "wall": "outer", "center": [0, 0],
             "r_inner": R2, "r_outer": R2 + t},
        ],
        "walls": walls,
        "boundary": {"wall_stress": "extrapolated"},
        "effects": {"viscosity": {}, "xsph": {}, "shifting": {}},
        "output": {"snapshot_interval": end_time / SNAPSHOTS, "monitor_interval": end_time / 100},
    }


def profile(pos, vel, fluid, dx: float):
    """Mean circumferential velocity of fluid particles in radial bins of width dx."""
    x, y = pos[fluid, 0], pos[fluid, 1]
    r = np.hypot(x, y)
    vphi = (x * vel[fluid, 1] - y * vel[fluid, 0]) / r
    edges = np.arange(R1, R2 + 0.5 * dx, dx)
    k = np.clip(np.digitize(r, edges) - 1, 0, edges.size - 2)
    cnt = np.bincount(k, minlength=edges.size - 1)
    rm = np.bincount(k, r, minlength=edges.size - 1) / np.maximum(cnt, 1)
    vm = np.bincount(k, vphi, minlength=edges.size - 1) / np.maximum(cnt, 1)
    keep = cnt > 0
    return rm[keep], vm[keep]


def run_case(w1: float, w2: float, dx: float, out: Path, progress: bool, end_time: float) -> dict:
    scene = scene_from_dict(scene_dict(w1, w2, dx, end_time), "couette")
    solver = Solver(scene)
    with Stopwatch() as sw:
        summary = run_scene(scene, out, progress=progress, solver=solver)
    late = [s for s in map(read_snapshot, snapshot_files(out)) if s.time >= 0.75 * end_time - 1e-9]
    steady = [profile(s.data["position"], s.data["velocity"], s.data["wall_group"] < 0, dx) for s in late]
    r, v = (np.mean([q[k] for q in steady], axis=0) for k in (0, 1))
    p = solver.particles
    r_end, v_end = profile(p.pos, p.vel, p.group < 0, dx)
    v1, v2 = w1 * R1, w2 * R2

    def normalised_error(radius, speed):
        return float(np.max(np.abs((speed - analytic(radius, w1, w2)) / (v2 - v1))))

    vn = (v - v1) / (v2 - v1)
    res = {"omega1": w1, "omega2": w2, "dx": dx, "particles": summary["particles"],
           "steps": summary["steps"], "wall_s": sw.seconds,
           "max_profile_error": normalised_error(r, v),
           "max_profile_error_final": normalised_error(r_end, v_end),
           "profile_snapshots": len(late),
           "_profile": ((r - R1) / (R2 - R1), vn)}
    if w1 == w2:
        res["max_angular_velocity_deviation"] = float(np.max(np.abs(v / r - w1)) / w1)
    return res


def run(dx: float | None = None, out: str | Path = "runs/validate/couette", progress: bool = True,
        end_time: float = END) -> dict:
    dx = dx or DX
    out = Path(out)
    cases = [run_case(w1, w2, dx, out / f"case{k + 1}", progress, end_time)
             for k, (w1, w2) in enumerate(CASES)]
    ref = read_csv("couette_axisymmetric_analytical.csv")
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.2))
    for k, c in enumerate(cases):
        rt, vn = c.pop("_profile")
        ax[k].plot(ref["r_tilde"], ref[f"vn_case{k + 1}"], "k-", label="analytic")
        ax[k].plot(rt, vn, "ro", mfc="none", label=f"SPH dx = {dx} m")
        ax[k].set(xlabel=r"$\tilde r$", ylabel=r"$\tilde v_\varphi$",
                  title=rf"$\omega_1$ = {c['omega1']:g}, $\omega_2$ = {c['omega2']:g} rad/s: "
                        f"max error {c['max_profile_error']:.3f}")
        ax[k].legend()
        ax[k].grid(alpha=0.3)
    fig.tight_layout()
    return {"case": "couette", "cases": cases, "figure": str(save_figure(fig, out / "couette.png"))}


def describe(r: dict) -> str:
    lines = ["couette: omega1, omega2, dx, particles, steps, wall s, max normalised profile error "
             "(steady: last quarter's mean; final)"]
    for c in r["cases"]:
        extra = (f", rigid-rotation angular velocity deviation {100 * c['max_angular_velocity_deviation']:.2f}%"
                 if "max_angular_velocity_deviation" in c else "")
        lines.append(f"  {c['omega1']:g} {c['omega2']:g} {c['dx']} {c['particles']} {c['steps']} "
                     f"{c['wall_s']:.1f}  {c['max_profile_error']:.4f}; {c['max_profile_error_final']:.4f}{extra}")
    lines.append(f"  figure {r['figure']}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(describe(run()))
