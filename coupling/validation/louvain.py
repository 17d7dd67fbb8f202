"""Louvain erosional dam break (seed sec. 3.4, fig. 7; NOTES.md item 2; Fraccarollo & Capart 2002).

A water column 1.0 m long and 0.1 m high rests on the left half of a 2.0 x 0.06 m bed of sand
(rho_s = 1540 kg/m^3, mu_s = mu_max = 5000 Pa s, friction angle 30 deg: the seed gives none),
in a tank with a soil floor and walls (sph_core.cases.louvain_dict). At t = 0 the column
collapses and its surge runs over the bed. Two runs: with the Chezy suspension model (eqs. 15-16)
and without it (the local viscosity from the material alone); both with gravity, viscosity,
XSPH, Smagorinsky LES (eq. 9) and Mohr-Coulomb soil (eq. 14).

Read-outs at t = 0.25, 0.5, 0.75 and 1.0 s, the same for both runs:
- phase of each particle from the soil concentration c (a Shepard sum over the movable
  particles within h, as the suspension model computes it, here evaluated for both runs):
  water c <= 0.3, suspension 0.3 < c < 0.6, soil c >= 0.6 (the thresholds of eq. 16);
- interfaces per dx-wide column: free surface (top of all fluid), top of the suspension
  (top of c > 0.3) and bed (top of c >= 0.6), each the highest particle centre + dx/2;
- eroded area: the sum over columns of max(0, bed_0 - bed) dx, bed_0 the bed as built at
  t = 0 (H_s = 0.06 m where dx divides it; at dx = 0.014 m four layers reach 0.056 m, and
  measured from H_s those missing 4 mm counted as 8e-3 m^2 eroded before the surge came);
- surge front: the largest x of a water particle + dx/2 (its material, not its phase), every
  0.01 s, against Ritter's dry-bed front x = L_w + 2 sqrt(g h0) t (h0 = 0.1 m), an upper bound.
  The tank ends at x = 2.0 m, so the front stops there.
Stability: finite state, density within +-3 % of each material's rho0, no particle below the
floor (z < 0) and none lost out of the domain.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from coupling.validation.common import Stopwatch, pyplot, save_figure
from sph_core.cases import LOUVAIN_BED, LOUVAIN_EFFECTS, LOUVAIN_WATER, louvain_dict
from sph_core.kernel import w_array
from sph_core.atomic import atomic_write_json
from sph_core.output import RunWriter
from sph_core.physics.body_force.gravity import G
from sph_core.physics.suspension.chezy import phase_labels
from sph_core.scene import scene_from_dict
from sph_core.solver import Solver

DX = 0.005  # the seed's spacing [m]
TIMES = (0.25, 0.5, 0.75, 1.0)  # snapshot times [s] (seed fig. 7)
FRONT_EVERY = 0.01  # front sampling interval [s]
LOWER, UPPER = 0.3, 0.6  # phase thresholds (eq. 16)
DENSITY_TOLERANCE = 0.03  # |rho / rho0 - 1| for a stable run
COLOURS = ("tab:blue", "gold", "tab:red")  # water, suspension, soil (seed fig. 7)


def concentration(solver) -> np.ndarray:
    """Soil concentration of each movable particle: sum_soil V_j W_ij / sum V_j W_ij."""
    p = solver.particles
    fluid = np.flatnonzero(p.group < 0)
    soil_mat = np.array([m.is_soil for m in solver.scene.materials])
    x = p.pos[fluid, :2]
    v = p.mass[fluid] / p.rho[fluid]
    is_soil = soil_mat[p.mat[fluid]]
    pairs = cKDTree(x).query_pairs(solver.h, output_type="ndarray")
    wij = w_array(np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1), solver.h, 2)
    w0 = w_array(np.zeros(1), solver.h, 2)[0]
    total = v * w0
    soil = np.where(is_soil, v * w0, 0.0)
    for a, b in ((0, 1), (1, 0)):
        np.add.at(total, pairs[:, a], v[pairs[:, b]] * wij)
        np.add.at(soil, pairs[:, a], np.where(is_soil[pairs[:, b]], v[pairs[:, b]], 0.0) * wij)
    return soil / total


def interfaces(x: np.ndarray, z: np.ndarray, c: np.ndarray, dx: float, length: float) -> dict:
    """Per dx-wide column over [0, length]: free surface, suspension top and bed [m] (nan: none)."""
    n = int(round(length / dx))
    col = np.clip(np.floor(x / dx).astype(int), 0, n - 1)
    out = {}
    for name, sel in (("surface", np.ones_like(c, bool)), ("suspension", c > LOWER), ("bed", c >= UPPER)):
        top = np.full(n, -np.inf)
        np.maximum.at(top, col[sel], z[sel] + 0.5 * dx)
        out[name] = np.where(np.isfinite(top), top, np.nan)
    out["x"] = (np.arange(n) + 0.5) * dx
    return out


def run_case(suspension: bool, dx: float, out: Path, progress: bool, end_time: float) -> dict:
    effects = [e for e in LOUVAIN_EFFECTS if suspension or e != "suspension"]
    name = "with_suspension" if suspension else "without_suspension"
    solver = Solver(scene_from_dict(louvain_dict(dx, effects, end_time), f"louvain ({name})"))
    p = solver.particles
    writer = RunWriter(out / name, "louvain")
    ls = LOUVAIN_BED[0]
    water = solver.scene.material_index("water")
    front_t, front_x = [], []
    snaps, stable, rho_dev, min_z = [], True, 0.0, math.inf
    times = [t for t in TIMES if t <= end_time + 1e-12] or [end_time]
    marks = sorted(set(np.round(np.arange(FRONT_EVERY, end_time + 1e-9, FRONT_EVERY), 10)) | set(times))
    built = p.group < 0
    bed_0 = interfaces(p.pos[built, 0], p.pos[built, 1], concentration(solver), dx, ls)["bed"]
    with Stopwatch() as clock:
        for t in marks:
            solver.advance_to(t)
            fluid = p.group < 0
            if solver.non_finite():
                stable = False
                break
            front_t.append(solver.t)
            front_x.append(float(p.pos[fluid & (p.mat == water), 0].max() + 0.5 * dx))
            rho_dev = max(rho_dev, float(np.abs(p.rho[fluid] / solver.eos.rho0[p.mat[fluid]] - 1.0).max()))
            min_z = min(min_z, float(p.pos[fluid, 1].min()))
            if progress:
                print(f"  {name}: t = {solver.t:.3f} s, front {front_x[-1]:.3f} m, steps {solver.steps}",
                      end="\r", flush=True)
            if any(abs(t - m) < 1e-9 for m in times):
                writer.snapshot(solver)
                c = concentration(solver)
                xz = p.pos[fluid, :2]
                iface = interfaces(xz[:, 0], xz[:, 1], c, dx, ls)
                eroded = float(np.nansum(np.clip(bed_0 - np.nan_to_num(iface["bed"], nan=0.0), 0.0, None)) * dx)
                phase = phase_labels(c, LOWER, UPPER)
                snaps.append({"t": solver.t, "x": xz[:, 0].copy(), "z": xz[:, 1].copy(), "phase": phase,
                              "interfaces": iface, "eroded_area_m2": eroded,
                              "front_m": front_x[-1]})
    if progress:
        print()
    stable = stable and rho_dev <= DENSITY_TOLERANCE and min_z >= 0.0 and solver.removed == 0
    return {"name": name, "stable": bool(stable), "times": [s["t"] for s in snaps],
            "front_m": [s["front_m"] for s in snaps], "eroded_area_m2": [s["eroded_area_m2"] for s in snaps],
            "steps": int(solver.steps), "wall_s": clock.seconds, "particles": int(p.n),
            "density_deviation_max": rho_dev, "min_z_m": min_z, "particles_removed": solver.removed,
            "bed_built_m": float(np.nanmean(bed_0)), "_front": (np.array(front_t), np.array(front_x)), "_snaps": snaps}


def ritter(t):
    """Dry-bed dam-break front x = L_w + 2 sqrt(g h0) t [m]."""
    return LOUVAIN_WATER[0] + 2.0 * np.sqrt(G * LOUVAIN_WATER[1]) * np.asarray(t)


def plot(runs: list[dict], out: Path) -> list[str]:
    plt = pyplot()
    figures = []
    n = max(len(r["_snaps"]) for r in runs)
    fig, axes = plt.subplots(n, len(runs), figsize=(7 * len(runs), 1.6 * n + 0.6), squeeze=False)
    for col, r in enumerate(runs):
        for row, s in enumerate(r["_snaps"]):
            ax = axes[row, col]
            ax.scatter(s["x"], s["z"], s=0.6, c=[COLOURS[k] for k in s["phase"]], linewidths=0)
            ax.set(xlim=(0.4, 2.0), ylim=(0.0, 0.17), aspect="equal")
            ax.set_title(f"{r['name'].replace('_', ' ')}, t = {s['t']:.2f} s", fontsize=8)
    fig.tight_layout()
    figures.append(str(save_figure(fig, out / "louvain_phases.png")))

    fig, axes = plt.subplots(n, 1, figsize=(9, 1.8 * n + 0.6), squeeze=False)
    for row in range(n):
        ax = axes[row, 0]
        for r, ls in zip(runs, ("-", "--")):
            if row >= len(r["_snaps"]):
                continue
            s = r["_snaps"][row]
            i = s["interfaces"]
            for key, colour in (("surface", "tab:blue"), ("suspension", "gold"), ("bed", "tab:red")):
                ax.plot(i["x"], i[key], ls, color=colour, lw=1,
                        label=f"{key}, {r['name'].replace('_', ' ')}" if row == 0 else None)
            ax.set_title(f"t = {s['t']:.2f} s", fontsize=8)
        ax.axhline(LOUVAIN_BED[1], color="0.5", lw=0.5)
        ax.set(xlim=(0.4, 2.0), ylim=(0.0, 0.17), ylabel="z [m]")
    axes[0, 0].legend(fontsize=6, ncol=2)
    axes[-1, 0].set_xlabel("x [m]")
    fig.tight_layout()
    figures.append(str(save_figure(fig, out / "louvain_interfaces.png")))

    fig, ax = plt.subplots(figsize=(7, 4))
    for r, ls in zip(runs, ("-", "--")):
        t, x = r["_front"]
        ax.plot(t, x, ls, label=r["name"].replace("_", " "))
    t = np.linspace(0.0, max(r["_front"][0][-1] for r in runs), 50)
    ax.plot(t, np.minimum(ritter(t), LOUVAIN_BED[0]), "k:", label="Ritter dry bed (upper bound)")
    ax.set(xlabel="t [s]", ylabel="surge front x [m]", title="Louvain erosional dam break")
    ax.legend(fontsize=8)
    fig.tight_layout()
    figures.append(str(save_figure(fig, out / "louvain_front.png")))
    return figures


def run(dx: float | None = None, out: str | Path = "runs/validate/louvain", progress: bool = True,
        end_time: float = TIMES[-1]) -> dict:
    dx = dx or DX
    out = Path(out)
    runs = [run_case(s, dx, out, progress, end_time) for s in (True, False)]
    figures = plot(runs, out)
    result = {"case": "louvain", "dx": dx, "figures": figures}
    for r in runs:
        result[r["name"]] = {k: v for k, v in r.items() if not k.startswith("_") and k != "name"}
    w, wo = result["with_suspension"], result["without_suspension"]
    result["ritter_front_m"] = [float(min(ritter(t), LOUVAIN_BED[0])) for t in w["times"]]
    result["front_difference_m"] = [a - b for a, b in zip(w["front_m"], wo["front_m"])]
    result["eroded_area_difference_m2"] = [a - b for a, b in zip(w["eroded_area_m2"], wo["eroded_area_m2"])]
    atomic_write_json(out / "result.json", result)
    return result


def describe(r: dict) -> str:
    w, wo = r["with_suspension"], r["without_suspension"]
    lines = [f"Louvain erosional dam break, dx = {r['dx']:g} m",
             f"{'t [s]':>6} {'front with':>10} {'without':>8} {'Ritter':>7} {'eroded with':>12} {'without':>9}  [m, m^2]"]
    for k, t in enumerate(w["times"]):
        lines.append(f"{t:6.2f} {w['front_m'][k]:10.3f} {wo['front_m'][k]:8.3f} {r['ritter_front_m'][k]:7.3f} "
                     f"{w['eroded_area_m2'][k]:12.2e} {wo['eroded_area_m2'][k]:9.2e}")
    for name, x in (("with suspension", w), ("without suspension", wo)):
        lines.append(f"{name}: {'stable' if x['stable'] else 'UNSTABLE'}, {x['particles']} particles, "
                     f"{x['steps']} steps, {x['wall_s']:.0f} s, max |rho/rho0 - 1| {x['density_deviation_max']:.4f}, "
                     f"min z {x['min_z_m']:.4f} m")
    lines += [f"figure: {f}" for f in r["figures"]]
    return "\n".join(lines)
