"""`kolk study stability`: the hard cases of tests/test_stability.py run with and without the
safeguard that keeps each stable, side by side (docs/stability.md shows the figure):

- still water in a tank, 20,000 steps: density diffusion (delta-SPH, Fourtakas et al. 2019) on / off;
- the Martin & Moyce dam break hitting the far wall: density diffusion on / off;
- the same dam break: the wall safety net ([boundary] repulsion) on / off, deepest particle past a wall face;
- a sand column at mu_max = 12 kPa s: the viscous term of eq. 17 on / off (dt from h / c alone:
  8 times the viscous limit; the column at rest stays stable either way).

Each run stops early when its peak speed passes STOP_SPEED x its scale (it has blown up).
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from coupling.validation.common import pyplot, save_figure
from sph_core.cases import A, dambreak_dict
from sph_core.integrator import CFL
from sph_core.physics.body_force.gravity import G
from sph_core.scene import scene_from_dict
from sph_core.solver import Solver

STOP_SPEED = 5.0  # a run is stopped as blown up beyond this many times its speed scale


def tank(dx: float = 0.025, diffusion: bool = True) -> dict:
    width, depth = 0.5, 0.25
    effects = {"gravity": {}, "viscosity": {}, "xsph": {}} | ({"density_diffusion": {}} if diffusion else {})
    return {"scene": {"name": "rest", "dim": 2, "dx": dx, "end_time": 100.0},
            "domain": {"min": [-0.1, -0.1], "max": [0.6, 0.5]},
            "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3}],
            "blocks": [{"name": "water", "kind": "box", "material": "water", "min": [0, 0], "max": [width, depth]},
                       {"name": "tank", "kind": "tank", "material": "water", "wall": "tank",
                        "min": [0, 0], "max": [width, 1.4 * depth]}],
            "initial": {"hydrostatic_level": depth}, "effects": effects}


def dambreak(diffusion: bool = True, repulsion: float | None = None) -> dict:
    eff = {"gravity": {}, "viscosity": {}, "xsph": {}} | ({"density_diffusion": {}} if diffusion else {})
    d = dambreak_dict(A / 10, eff)
    if repulsion is not None:
        d["boundary"] = {"repulsion": repulsion}
    return d


def sand_column(mu_max: float = 12_000.0) -> dict:
    return {"scene": {"name": "soil", "dim": 2, "dx": 0.02, "end_time": 1.0},
            "domain": {"min": [-0.1, -0.1], "max": [0.4, 0.4]},
            "materials": [{"name": "sand", "rho0": 1600.0, "viscosity": 1e-3, "friction_angle": 30.0,
                           "cohesion": 0.0, "max_viscosity": mu_max}],
            "blocks": [{"name": "sand", "kind": "box", "material": "sand", "min": [0, 0], "max": [0.2, 0.2]},
                       {"name": "tank", "kind": "tank", "material": "sand", "wall": "tank",
                        "min": [0, 0], "max": [0.2, 0.3]}],
            "sound": {"v_max": 2.0}, "initial": {"hydrostatic_level": 0.2},
            "effects": {"gravity": {}, "viscosity": {}, "soil": {}}}


def trace(d: dict, steps: int | None = None, t_end: float | None = None, speed_scale: float = 1.0,
          dt_rule=None, inside=None) -> dict:
    """Step a scene, recording per step: time, peak speed / speed_scale, max |rho / rho0 - 1|, and
    with inside = (lo, hi) the deepest fluid particle past the box's faces [spacings]."""
    s = Solver(scene_from_dict(d, d["scene"]["name"]))
    p = s.particles
    rows = []
    t0 = time.perf_counter()
    status = "stable"
    while (steps is None or s.steps < steps) and (t_end is None or s.t < t_end):
        s.step(None if dt_rule is None else dt_rule(s))
        fl = p.group < 0
        speed = float(np.sqrt((p.vel[fl] ** 2).sum(axis=1)).max()) / speed_scale
        dev = float(np.abs(p.rho[fl] / s.eos.rho0[p.mat[fl]] - 1.0).max())
        past = 0.0
        if inside is not None:
            x = p.pos[fl, : s.dim]
            past = float(max((inside[0] - x).max(), (x - inside[1]).max(), 0.0)) / s.scene.dx
        rows.append((s.t, speed, dev, past))
        if s.non_finite() or speed > STOP_SPEED:
            status = f"blew up at t = {s.t:.3g} s, step {s.steps}"
            break
    r = np.array(rows)
    return {"t": r[:, 0], "speed": r[:, 1], "rho_dev": r[:, 2], "past_wall": r[:, 3], "steps": s.steps,
            "wall_s": time.perf_counter() - t0, "status": status, "particles": p.n, "removed": s.removed}


def run(out: str | Path = "runs/study/stability", quick: bool = False) -> dict:
    out = Path(out)
    n_rest = 5000 if quick else 20_000
    scale_rest = math.sqrt(G * 0.25)
    cases = {
        "tank at rest, density diffusion": trace(tank(), steps=n_rest, speed_scale=scale_rest),
        "tank at rest, no density diffusion": trace(tank(diffusion=False), steps=n_rest, speed_scale=scale_rest),
        "dam break, density diffusion": trace(dambreak(), t_end=1.0, speed_scale=math.sqrt(2 * G * 2 * A),
                                              inside=((0.0, 0.0), (15 * A, 10.0))),
        "dam break, no density diffusion": trace(dambreak(False), t_end=1.0, speed_scale=math.sqrt(2 * G * 2 * A),
                                                 inside=((0.0, 0.0), (15 * A, 10.0))),
        "dam break, no wall safety net": trace(dambreak(repulsion=0.0), t_end=1.0,
                                               speed_scale=math.sqrt(2 * G * 2 * A), inside=((0.0, 0.0), (15 * A, 10.0))),
    }
    acoustic = lambda s: CFL * s.h / s.eos.c  # noqa: E731  eq. 17 without its viscous term
    n_soil = 1000 if quick else 3000
    cases["sand at mu_max, eq. 17"] = trace(sand_column(), steps=n_soil, speed_scale=math.sqrt(G * 0.2))
    cases["sand at mu_max, dt = 0.2 h / c only"] = trace(sand_column(), steps=n_soil, speed_scale=math.sqrt(G * 0.2),
                                                          dt_rule=acoustic)
    figure = _figure(cases, out / "stability.png")
    summary = {name: {"status": c["status"], "steps": c["steps"], "wall_s": c["wall_s"], "particles": c["particles"],
                      "particles_removed": c["removed"],
                      "max_speed_over_scale": float(np.nanmax(c["speed"])),
                      "max_density_deviation": float(np.nanmax(c["rho_dev"])),
                      "max_past_wall_spacings": float(np.nanmax(c["past_wall"]))} for name, c in cases.items()}
    return {"case": "stability", "cases": summary, "figure": str(figure)}


def _figure(cases: dict, path: Path) -> Path:
    fig, axes = pyplot().subplots(2, 2, figsize=(11, 7.5))
    panels = [(axes[0, 0], "tank at rest", "speed", "peak speed / sqrt(g H)"),
              (axes[0, 1], "dam break,", "rho_dev", "max |rho / rho0 - 1|"),
              (axes[1, 0], "dam break", "past_wall", "deepest particle past a wall face [dx]"),
              (axes[1, 1], "sand at mu_max", "speed", "peak speed / sqrt(g H)")]
    for ax, prefix, key, label in panels:
        for name, c in cases.items():
            if not name.startswith(prefix) or (key == "past_wall" and "density diffusion" in name and "no " in name):
                continue
            x = c["t"] if not prefix.startswith("sand") else np.arange(1, c["t"].size + 1)
            ax.plot(x, c[key], lw=1.0, label=f"{name.split(', ', 1)[1]} ({c['status']})")
        ax.set_yscale("linear" if key == "past_wall" else "log")
        ax.set_xlabel("step" if prefix.startswith("sand") else "t [s]")
        ax.set_ylabel(label)
        ax.set_title(prefix.rstrip(","), fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def describe(r: dict) -> str:
    lines = ["stability: each hard case with and without its safeguard"]
    for name, c in r["cases"].items():
        lines.append(f"  {name}: {c['status']}, {c['steps']} steps in {c['wall_s']:.1f} s; peak speed "
                     f"{c['max_speed_over_scale']:.3g} x scale, density {100 * c['max_density_deviation']:.2f} %, "
                     f"past a wall {c['max_past_wall_spacings']:.2f} dx")
    lines.append(f"figure: {r['figure']}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(describe(run()))
