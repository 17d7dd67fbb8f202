"""Hydrostatic tank: a 2D water column 1 m deep and 1 m wide at rest for 2 s.

Checks: the pressure at the centre of the lowest fluid layer against rho0 g (H - dx/2)
(averaged over the last 0.5 s), peak speed against sqrt(g H), and that no fluid
particle leaves the tank. Runs in about 15 s at dx = 0.02 m.

The tank uses the seed's dynamic walls (sec. 2.6): at rest they start with the
fluid's hydrostatic density and stay quiet (peak speed 0.23 % of sqrt(gH)); the
generalised walls give a start-up transient at the free-surface corners of 1.2 %
(docs/validation.md).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from coupling.validation.common import Stopwatch, pyplot, save_figure
from sph_core.output import read_timeseries
from sph_core.physics.body_force.gravity import G
from sph_core.run import run_scene
from sph_core.scene import scene_from_dict
from sph_core.solver import Solver

DEPTH = 1.0  # water depth H [m]
WIDTH = 1.0  # tank width [m]
DX = 0.02  # default particle spacing [m]
END = 2.0  # simulated time [s]


def scene_dict(dx: float = DX, end_time: float = END) -> dict:
    return {
        "scene": {"name": "hydrostatic", "dim": 2, "dx": dx, "end_time": end_time},
        "domain": {"min": [-4 * dx, -4 * dx], "max": [WIDTH + 4 * dx, 1.3 * DEPTH]},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1.0e-3}],
        "blocks": [
            {"name": "water", "kind": "box", "material": "water", "min": [0, 0], "max": [WIDTH, DEPTH]},
            {"name": "tank", "kind": "tank", "material": "water", "wall": "tank",
             "min": [0, 0], "max": [WIDTH, 1.2 * DEPTH]},
        ],
        "initial": {"hydrostatic_level": DEPTH},
        "boundary": {"walls": "dynamic"},
        "effects": {"gravity": {}, "viscosity": {}, "xsph": {}},
        "output": {"snapshot_interval": end_time / 4, "monitor_interval": end_time / 200},
        "monitors": [{"name": "p_bottom", "kind": "pressure", "material": "water",
                      "point": [0.5 * WIDTH, 0.5 * dx]}],
    }


def run(dx: float | None = None, out: str | Path = "runs/validate/hydrostatic",
        progress: bool = True, end_time: float = END) -> dict:
    dx = dx or DX
    out = Path(out)
    scene = scene_from_dict(scene_dict(dx, end_time), "hydrostatic")
    solver = Solver(scene)
    with Stopwatch() as sw:
        summary = run_scene(scene, out, progress=progress, solver=solver)
    ts = read_timeseries(out / "timeseries.h5")
    late = ts["time"] >= ts["time"][-1] - 0.25 * end_time
    p_ref = 1000.0 * G * (DEPTH - 0.5 * dx)
    p_bottom = float(np.mean(ts["p_bottom"][late]))
    p = solver.particles
    fluid = p.group < 0
    x, y = p.pos[fluid, 0], p.pos[fluid, 1]
    escaped = int(np.sum((x < 0) | (x > WIDTH) | (y < 0))) + solver.removed  # removed: left the domain
    result = {
        "case": "hydrostatic", "dx": dx, "particles": p.n, "steps": summary["steps"],
        "wall_s": sw.seconds, "bottom_pressure": p_bottom, "bottom_pressure_ref": p_ref,
        "bottom_pressure_error": (p_bottom - p_ref) / p_ref,
        "max_speed_ratio": float(np.max(ts["max_speed"][1:]) / math.sqrt(G * DEPTH)),
        "escaped": escaped, "out": str(out),
    }
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(ts["time"], ts["p_bottom"] / 1e3, label="SPH, lowest layer")
    ax[0].axhline(p_ref / 1e3, color="k", ls="--", label=r"$\rho_0 g (H - dx/2)$")
    ax[0].set(xlabel="t [s]", ylabel="pressure [kPa]", title="bottom pressure")
    ax[0].legend()
    ax[1].semilogy(ts["time"][1:], ts["max_speed"][1:] / math.sqrt(G * DEPTH))
    ax[1].axhline(0.01, color="r", ls="--", label="1% limit")
    ax[1].set(xlabel="t [s]", ylabel=r"max |v| / $\sqrt{gH}$", title="spurious velocities")
    ax[1].legend()
    fig.tight_layout()
    result["figure"] = str(save_figure(fig, out / "hydrostatic.png"))
    return result


def describe(r: dict) -> str:
    return (f"hydrostatic dx={r['dx']}: {r['particles']} particles, {r['steps']} steps, {r['wall_s']:.1f} s; "
            f"bottom pressure {r['bottom_pressure']:.1f} Pa vs {r['bottom_pressure_ref']:.1f} Pa "
            f"({100 * r['bottom_pressure_error']:+.2f}%), max |v|/sqrt(gH) = {r['max_speed_ratio']:.2e}, "
            f"escaped {r['escaped']}; figure {r['figure']}")


if __name__ == "__main__":
    print(describe(run()))
