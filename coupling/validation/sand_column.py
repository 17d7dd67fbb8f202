"""3D sand column collapse of seed sec. 3.3: the Mohr-Coulomb soil of eq. 14 in 3D.

The seed's column: cohesionless sand 0.03 x 0.03 x 0.1 m (square base b, height H0),
rho = 1600 kg/m^3, friction angle 45 deg, mu_max = 12 kPa s, dx = 0.005 m (6 x 6 x 20 =
720 particles), standing on a fixed floor (three layers of wall particles of the same sand,
so the floor is rough, 2 W x 2 W wide) with nothing around it. It collapses under gravity
until it comes to rest (peak speed below 2 % of sqrt(g H0)), run at the seed's dx and at
dx / 2 (the default runs both). Each run keeps its figures and deposit in the output folder
(run_dx<dx>.json, deposit_dx<dx>.npz); the report covers every run found there, so the
resolutions may be run one at a time (--dx 0.0025 on its own).

Reported for each run, from the particles at rest:
- runout R: the largest horizontal distance of a soil particle centre from the column's axis,
  + dx/2; and its mean over 16 equal sectors of azimuth (the square base spreads further
  along its diagonals than along its sides).
- the deposit's extent: the distance from the axis within which 99 % of the sand's volume
  lies, and its edge, where its mean thickness on 5 mm rings falls below 1 mm
  (coupling.validation.deposit): the farthest particle is one parcel of dx^3 sand;
- flank angle: least-squares line z(r) through the top particle (+ dx/2) of each dx x dx
  column of the deposit, r the column centre's distance from the axis, over the columns
  whose top lies between 20 % and 80 % of the deposit height
  (coupling.validation.granular_collapse.flank_angle, the same method as the 2D case);
- deposit height H: highest particle centre + dx/2;
- the laws of ../shared/reference/granular_column_seed_case_predictions.csv beside them:
  axisymmetric Lube et al. (2004) runout and height, Lajeunesse et al. (2004) runout, with
  the equal-area radius R0 = b / sqrt(pi) (a = H0 / R0 = 5.9). That file's note applies:
  a tall column leaves a low deposit (mean slope 13-16 deg) whatever the friction angle, so
  the flank angle against phi = 45 deg is the seed's claim, checked, not a law.
mu_max sets the viscous time step of eq. 17: 0.2 rho h^2 / mu_max = 3.8e-6 s at dx = 0.005 m
and 9.6e-7 s at 0.0025 m, so the finer run takes about four times the steps of eight times
the particles' worth of column.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from coupling.validation.common import load_run_files, pyplot, reference_dir, save_figure, save_run_files
from coupling.validation.deposit import measures
from coupling.validation.granular_collapse import REST, collapse, flank_angle
from sph_core.atomic import atomic_write_json
from sph_core.output import RunWriter
from sph_core.physics.body_force.gravity import G
from sph_core.scene import scene_from_dict

B = 0.03  # column base side [m]
H0 = 0.1  # column height [m]
W = 0.11  # floor half-width [m]: past the widest runout law (0.099 m)
RHO = 1600.0
PHI = 45.0
MU_MAX = 12000.0
DXS = (0.005, 0.0025)  # the seed's spacing and half of it
END = 1.0  # longest simulated time [s]
SECTORS = 16
EDGE_BIN = 0.005  # the deposit's thickness profile on bins this wide (the seed's dx) [m]
SETTLE_S = 0.1  # settled: runout and top moved less than 0.1 dx over this long [s]
PROGRESS_S = 0.05  # simulated time between progress records [s]
R0 = B / math.sqrt(math.pi)  # equal-area radius of the base
# neighbour lists kept while no particle moves more than 2.5 % of h: at the viscous time step
# a grain moves 1e-6 m a step, and rebuilding the lists every step was 45 % of it
SKIN = 0.05


def scene_dict(dx: float, end_time: float = END) -> dict:
    return {
        "scene": {"name": "sand_column", "dim": 3, "dx": dx, "end_time": end_time, "skin": SKIN},
        "domain": {"min": [-W - 4 * dx, -W - 4 * dx, -4 * dx], "max": [W + 4 * dx, W + 4 * dx, 1.2 * H0]},
        "materials": [{"name": "sand", "rho0": RHO, "viscosity": 1.0e-3, "friction_angle": PHI,
                       "cohesion": 0.0, "max_viscosity": MU_MAX}],
        "blocks": [
            {"name": "column", "kind": "box", "material": "sand",
             "min": [-B / 2, -B / 2, 0.0], "max": [B / 2, B / 2, H0]},
            {"name": "floor", "kind": "box", "material": "sand", "wall": "floor",
             "min": [-W, -W, -3 * dx], "max": [W, W, 0.0]},
        ],
        "initial": {"hydrostatic_level": H0},
        "effects": {"gravity": {}, "viscosity": {}, "xsph": {}, "soil": {}},
    }


def radial_front(pos: np.ndarray, dx: float) -> float:
    """Largest distance of a particle centre from the axis x = y = 0, + dx/2."""
    return float(np.hypot(pos[:, 0], pos[:, 1]).max() + 0.5 * dx)


def sector_runout(pos: np.ndarray, dx: float) -> float:
    """Mean over SECTORS azimuth sectors of each sector's largest radius, + dx/2."""
    r = np.hypot(pos[:, 0], pos[:, 1])
    sector = ((np.arctan2(pos[:, 1], pos[:, 0]) + math.pi) / (2 * math.pi) * SECTORS).astype(int) % SECTORS
    far = np.zeros(SECTORS)
    np.maximum.at(far, sector, r)
    return float(far.mean() + 0.5 * dx)


def deposit(pos: np.ndarray, dx: float) -> dict:
    """Height (highest sand centre + dx/2) and flank angle of the sand at `pos`."""
    return {"height_m": float(pos[:, 2].max() + 0.5 * dx),
            "flank_angle_deg": flank_angle(pos[:, :2], pos[:, 2], dx)}


def laws() -> dict:
    """Runout and height predicted for this column (equal-area radius), by law id."""
    text = (reference_dir() / "granular_column_seed_case_predictions.csv").read_text().splitlines()
    rows = csv.DictReader(ln for ln in text if ln.strip() and not ln.startswith("#"))
    return {r["law_or_method"]: float(r["value"]) for r in rows
            if r["R0_definition"].startswith("equal-area")
            and r["quantity"] in ("runout_R_inf", "final_height_H_inf")}


def checkpoint_path(out: Path, dx: float) -> Path:
    return out / f"checkpoint_dx{dx:g}.h5"


def one_run(dx: float, end_time: float, progress: bool, out: Path) -> dict:
    """One collapse; every PROGRESS_S of simulated time the deposit's figures so far go to
    out/progress_dx<dx>.json, and every few minutes of wall time its state to
    out/checkpoint_dx<dx>.h5: a run that is stopped goes on from there when started again
    (the checkpoint is removed once the run is saved)."""
    scene = scene_from_dict(scene_dict(dx, end_time), f"sand_column dx={dx}")
    checkpoint = checkpoint_path(out, dx)
    progress_file = out / f"progress_dx{dx:g}.json"
    history = json.loads(progress_file.read_text()) if checkpoint.exists() and progress_file.exists() else []

    def record(t, front, speed, pos):
        if t + 1e-9 >= PROGRESS_S * (len(history) + 1):
            history.append({"t": t, "runout_m": front, "max_speed": speed, **deposit(pos, dx)})
            atomic_write_json(progress_file, history)

    r = collapse(scene, end_time, True, progress, height=H0, front_of=radial_front, settle_s=SETTLE_S,
                 on_chunk=record, checkpoint=checkpoint)
    s = r["solver"]
    pos = r["pos"]
    speed_ratio = float(r["speed"][-1] / math.sqrt(G * H0))
    return {
        "dx": dx, "particles": s.particles.n, "soil_particles": int(len(pos)), "steps": s.steps,
        "wall_s": r["wall_s"], "stable": r["stable"], "t_rest_s": float(r["times"][-1]),
        "stopped": r["stopped"], "at_rest": speed_ratio < REST, "final_speed_ratio": speed_ratio,
        "runout_m": float(r["front"][-1]), "runout_sector_mean_m": sector_runout(pos, dx),
        **measures(pos, dx, 3, H0, EDGE_BIN),
        **deposit(pos, dx), "density_deviation_max": r["rho_dev_max"], "min_z_m": r["min_z"],
        "on_floor": bool(np.all(np.abs(pos[:, :2]) < W)),
        "_solver": s, "_pos": pos, "_times": r["times"], "_front": r["front"],
    }


def run(dx: float | None = None, out: str | Path = "runs/validate/sand_column",
        progress: bool = True, end_time: float = END) -> dict:
    out = Path(out)
    dxs = [dx] if dx else list(DXS)
    fresh = {}
    for d in sorted(dxs, reverse=True):  # coarse first; each run kept as it ends
        fresh[d] = one_run(d, end_time, progress, out)
        save_run(fresh[d], out)
        checkpoint_path(out, d).unlink(missing_ok=True)
    try:
        law = laws()
    except FileNotFoundError:
        law = {}
    runs = load_runs(out)
    if runs[-1]["dx"] in fresh:  # the finest run's particles (an earlier one's are there already)
        RunWriter(out, "sand_column").snapshot(fresh[runs[-1]["dx"]]["_solver"])
    plot(runs, law, out)
    runs_ = [public(r) for r in runs]
    result = {"case": "sand_column", **runs_[-1], "runout_law_m": law.get("lube2004_runout_high", math.nan),
              "runout_laws_m": {k: v for k, v in law.items() if "runout" in k},
              "height_law_m": law.get("lube2004_height_high (memory)", math.nan),
              "phi_deg": PHI, "mu_max": MU_MAX, "aspect_ratio": H0 / R0, "runs": runs_,
              "out": str(out), "figure": str(out / "sand_column.png")}
    return result


def public(r: dict) -> dict:
    return {k: v for k, v in r.items() if not k.startswith("_")}


def save_run(r: dict, out: Path) -> None:
    save_run_files(out / f"run_dx{r['dx']:g}.json", public(r), out / f"deposit_dx{r['dx']:g}.npz",
                   {"pos": r["_pos"], "times": r["_times"], "front": r["_front"]})


def load_runs(out: Path) -> list[dict]:
    """Every finished run in `out`, from this or an earlier invocation, coarse to fine."""
    runs = []
    for f in out.glob("run_dx*.json"):
        r, a = load_run_files(f, f.with_name(f"deposit_{f.stem[4:]}.npz"))
        runs.append({**r, "_pos": a["pos"], "_times": a["times"], "_front": a["front"]})
    return sorted(runs, key=lambda r: -r["dx"])


def plot(runs: list[dict], law: dict, out: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
    colours = ("tab:red", "tab:blue", "tab:green")
    for r, c in zip(runs, colours):
        pos = r["_pos"]
        ax[0].scatter(np.hypot(pos[:, 0], pos[:, 1]), pos[:, 2], s=1, c=c,
                      label=f"dx = {r['dx']:g} m, t = {r['t_rest_s']:.2f} s, flank {r['flank_angle_deg']:.1f} deg")
        ax[2].plot(r["_times"], r["_front"], c=c, label=f"dx = {r['dx']:g} m")
    fine = runs[-1]["_pos"]
    ax[1].scatter(fine[:, 0], fine[:, 1], s=1, c=fine[:, 2], cmap="viridis")
    for k, (name, value) in enumerate(sorted((k, v) for k, v in law.items() if "runout" in k)):
        ls = (":", "--")[k % 2]
        ax[0].axvline(value, color="k", ls=ls, lw=0.8)
        ax[2].axhline(value, color="k", ls=ls, lw=0.8, label=name)
        ax[1].add_patch(plt.Circle((0, 0), value, fill=False, ls=ls, lw=0.8))
    r45 = np.linspace(0, 0.05, 2)
    ax[0].plot(r45, runs[-1]["height_m"] - r45, "k-", lw=0.5, label="45 deg")
    ax[0].set(xlabel="distance from the axis r [m]", ylabel="z [m]", title="deposit, all particles",
              ylim=(0, H0 * 0.6))
    ax[0].legend(fontsize=7)
    ax[1].set(xlabel="x [m]", ylabel="y [m]", title=f"deposit seen from above, dx = {runs[-1]['dx']:g} m",
              aspect="equal", xlim=(-W, W), ylim=(-W, W))
    ax[2].set(xlabel="t [s]", ylabel="runout R [m]", title="runout over time (runout laws dashed)")
    ax[2].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out / "sand_column.png")


def describe(r: dict) -> str:
    lines = [f"3D sand column (phi = {r['phi_deg']:g} deg, mu_max = {r['mu_max']:g} Pa s, a = {r['aspect_ratio']:.1f}):"]
    for run_ in r["runs"]:
        lines.append(
            f"  dx = {run_['dx']:g} m: {run_['particles']} particles ({run_['soil_particles']} sand), "
            f"{run_['steps']} steps, {run_['wall_s']:.0f} s; "
            f"{run_['stopped']} at t = {run_['t_rest_s']:.2f} s "
            f"(max |v|/sqrt(g H0) = {run_['final_speed_ratio']:.3f}); "
            f"runout {run_['runout_m']:.4f} m (sector mean {run_['runout_sector_mean_m']:.4f} m, "
            f"99 % of the volume within {run_.get('extent_99_m', math.nan):.4f} m, "
            f"edge {run_.get('edge_m', math.nan):.4f} m), "
            f"height {run_['height_m']:.4f} m, flank angle {run_['flank_angle_deg']:.1f} deg, "
            f"max |rho/rho0 - 1| = {run_['density_deviation_max']:.4f}, min z = {run_['min_z_m']:.4f} m")
    laws_ = ", ".join(f"{k} {v:.4f} m" for k, v in r["runout_laws_m"].items())
    lines.append(f"  laws: runout {laws_}; height {r['height_law_m']:.4f} m (Lube 2004, memory level); "
                 f"figure {r['figure']}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(describe(run()))
