"""2D granular column collapse: the Mohr-Coulomb soil model of seed sec. 2.4 (eq. 14).

A column of cohesionless sand L0 = 0.04 m long and H0 = 0.08 m high (aspect ratio
a = H0/L0 = 2), rho = 1600 kg/m^3, friction angle 35 deg, mu_max = 1000 Pa s, stands against
the back wall of a 0.3 m floor (walls of the same sand, so the floor is rough) and
collapses under gravity until it comes to rest (peak speed below 2% of sqrt(g H0)).
The same column of a Newtonian fluid of the same density (the sand's own mu = 1e-3 Pa s,
[effects.soil] off) is run until its front reaches 90% of the floor (or as long as the
sand ran): it does not stop. Reported: the
runout L (largest x of a soil particle centre + dx/2, from the back wall) of both (of the
sand, also the extent of 99 % of its volume and its edge: coupling.validation.deposit), the
planar scaling law of Lube et al. (2005), (L - L0)/L0 = 1.2 a for a < 2.3
(../shared/reference/granular_column_collapse_scaling_laws.csv, 'secondary'), the flank
angle of the deposit (least-squares line through the top particle of each dx-wide column,
over the columns whose surface lies between 20% and 80% of the deposit height), density
deviation, floor crossings. mu_max sets the viscous time step of eq. 17 (about 3e-5 s at
dx = 4 mm); runs in about 10 s at the default dx = 0.004 m.
"""
from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np

from coupling.validation.common import Stopwatch, pyplot, reference_dir, save_figure
from coupling.validation.deposit import measures
from sph_core.checkpoint import read_checkpoint, write_checkpoint
from sph_core.output import RunWriter
from sph_core.physics.body_force.gravity import G
from sph_core.scene import scene_from_dict
from sph_core.solver import Solver

L0 = 0.04  # column length [m]
H0 = 0.08  # column height [m]
FLOOR = 0.3  # floor length [m]
RHO = 1600.0  # sand density [kg/m^3]
PHI = 35.0  # friction angle [deg]
MU_MAX = 1000.0  # cap of eq. 14 [Pa s]
DX = 0.004  # default particle spacing [m]
END = 1.0  # longest simulated time [s]
CHUNK = 0.01  # sampling interval [s]
REST = 0.02  # at rest below REST * sqrt(g H0)
T_MIN = 0.15  # not at rest before this time [s] (the column starts at rest)
SETTLE_DX = 0.1  # a settled deposit's front and top move less than this many dx (collapse)
NEWTONIAN_STOP = 0.9  # the Newtonian run stops when its front reaches this share of the floor
CHECKPOINT_EVERY_S = 300.0  # wall seconds between checkpoints of a run that writes them


def scene_dict(dx: float = DX, soil: bool = True, end_time: float = END, phi: float = PHI,
               mu_max: float = MU_MAX) -> dict:
    effects = {"gravity": {}, "viscosity": {}, "xsph": {}}
    if soil:
        effects["soil"] = {}
    return {
        "scene": {"name": "granular_collapse", "dim": 2, "dx": dx, "end_time": end_time},
        "domain": {"min": [-4 * dx, -4 * dx], "max": [FLOOR + 4 * dx, 1.5 * H0]},
        "materials": [{"name": "sand", "rho0": RHO, "viscosity": 1.0e-3, "friction_angle": phi,
                       "cohesion": 0.0, "max_viscosity": mu_max}],
        "blocks": [
            {"name": "column", "kind": "box", "material": "sand", "min": [0, 0], "max": [L0, H0]},
            {"name": "tank", "kind": "tank", "material": "sand", "wall": "tank",
             "min": [0, 0], "max": [FLOOR, 1.2 * H0]},
        ],
        "initial": {"hydrostatic_level": H0},
        "effects": effects,
    }


def runout_law(a: float) -> tuple[float, str]:
    """L_inf from the planar laws of Lube et al. 2005 in the reference CSV."""
    path = reference_dir() / "granular_column_collapse_scaling_laws.csv"
    rows = [r for r in csv.DictReader(ln for ln in path.read_text().splitlines()
                                      if ln.strip() and not ln.startswith("#"))]
    law = {r["law_id"]: r for r in rows}
    r = law["lube2005_runout_low"] if a < 2.3 else law["lube2005_runout_high"]
    return L0 * (1.0 + float(r["coefficient"]) * a ** float(r["exponent"])), r["law_id"]


def flank_angle(horizontal: np.ndarray, z: np.ndarray, dx: float) -> float:
    """Angle [deg] of the least-squares line through the top particle (+ dx/2) of each
    dx-wide column, over the columns with surface between 20% and 80% of the maximum.
    horizontal: x (n,) in 2D, the line is z(x); (x, y) (n, 2) in 3D, the line is z(r)
    with r the distance of the column's centre from the vertical axis x = y = 0."""
    cells = np.floor(np.reshape(horizontal, (len(z), -1)) / dx).astype(np.int64)
    cols, which = np.unique(cells, axis=0, return_inverse=True)
    tops = np.full(len(cols), -np.inf)
    np.maximum.at(tops, which.ravel(), z + 0.5 * dx)
    centres = (cols + 0.5) * dx
    coord = centres[:, 0] if centres.shape[1] == 1 else np.hypot(centres[:, 0], centres[:, 1])
    zmax = tops.max()
    sel = (tops > 0.2 * zmax) & (tops < 0.8 * zmax)
    if np.unique(coord[sel]).size < 2:
        return math.nan
    slope = np.polyfit(coord[sel], tops[sel], 1)[0]
    return math.degrees(math.atan(abs(slope)))


def front_2d(pos: np.ndarray, dx: float) -> float:
    """Runout from the back wall: largest x of a soil particle centre + dx/2."""
    return float(pos[:, 0].max() + 0.5 * dx)


def collapse(scene, t_end: float, stop_at_rest: bool, progress: bool,
             stop_front: float = math.inf, height: float = H0, front_of=front_2d,
             settle_s: float | None = None, on_chunk=None, checkpoint: Path | None = None,
             checkpoint_every_s: float = CHECKPOINT_EVERY_S) -> dict:
    """Step in CHUNK intervals; stop at rest (speed below REST sqrt(g height), after
    T_MIN), when the front (front_of(positions, dx)) passes stop_front, or at t_end.
    With settle_s (and stop_at_rest), also stop once the deposit has settled: its front
    and its top (highest particle) each moved less than SETTLE_DX dx over the last
    settle_s seconds. "stopped" says which. on_chunk(t, front, speed, positions) is called
    after each chunk (progress records of long runs). With `checkpoint` (a path), the run
    writes its state there after a chunk once checkpoint_every_s wall seconds have passed
    since the last, and a run that finds one goes on from it (sph_core.checkpoint);
    wall_s then counts the earlier runs' stepping too."""
    s = Solver(scene)
    p = s.particles
    up = scene.dim - 1
    v_ref = math.sqrt(G * height)
    times, front, speed, top = [0.0], [], [], []
    stopped = "end time"
    rho_dev = 0.0
    stable = True
    wall_before = 0.0
    if checkpoint is not None and Path(checkpoint).exists():
        r = read_checkpoint(checkpoint, s)
        times, front, speed, top = (list(r[k]) for k in ("times", "front", "speed", "top"))
        rho_dev, wall_before = float(r["rho_dev"][0]), float(r["wall_s"][0])
        print(f"{checkpoint}: going on from t = {s.t:.4g} s, step {s.steps}")
    last_write = time.perf_counter()

    def sample():
        fl = p.group < 0
        front.append(front_of(p.pos[fl], scene.dx))
        speed.append(float(np.sqrt((p.vel[fl] ** 2).sum(1)).max()))
        top.append(float(p.pos[fl, up].max()))
        return fl

    if not front:
        sample()
    with Stopwatch() as sw:
        while s.t < t_end - 1e-12:
            s.advance_to(min(s.t + CHUNK, t_end))
            fl = sample()
            times.append(s.t)
            if s.non_finite():
                stable = False
                break
            rho_dev = max(rho_dev, float(np.abs(p.rho[fl] / s.eos.rho0[p.mat[fl]] - 1).max()))
            if checkpoint is not None and time.perf_counter() - last_write >= checkpoint_every_s:
                write_checkpoint(checkpoint, s, {"times": times, "front": front, "speed": speed, "top": top,
                                                 "rho_dev": [rho_dev], "wall_s": [wall_before + sw.elapsed()]})
                last_write = time.perf_counter()
            if on_chunk is not None:
                on_chunk(s.t, front[-1], speed[-1], p.pos[fl])
            if progress:
                print(f"  t = {s.t:.3f} s, {s.steps} steps, front {front[-1]:.4f} m, "
                      f"max |v| {speed[-1]:.3g} m/s", end="\r", flush=True)
            if stop_at_rest and s.t >= T_MIN and speed[-1] < REST * v_ref:
                stopped = "at rest"
                break
            if stop_at_rest and settle_s and s.t >= T_MIN + settle_s:
                back = len(times) - 1 - int(round(settle_s / CHUNK))
                if all(abs(x[-1] - x[back]) < SETTLE_DX * scene.dx for x in (front, top)):
                    stopped = "settled"
                    break
            if front[-1] >= stop_front:
                stopped = "front"
                break
    if progress:
        print()
    fl = p.group < 0
    return {"solver": s, "times": np.array(times), "front": np.array(front), "stopped": stopped,
            "speed": np.array(speed), "stable": stable, "wall_s": wall_before + sw.seconds,
            "rho_dev_max": rho_dev, "min_z": float(p.pos[fl, up].min()),
            "pos": p.pos[fl].copy()}


def run(dx: float | None = None, out: str | Path = "runs/validate/granular_collapse",
        progress: bool = True, end_time: float = END, phi: float = PHI,
        mu_max: float = MU_MAX) -> dict:
    dx = dx or DX
    out = Path(out)
    soil = collapse(scene_from_dict(scene_dict(dx, True, end_time, phi, mu_max), "granular_collapse"),
                    end_time, True, progress)
    t_rest = float(soil["times"][-1])
    newt = collapse(scene_from_dict(scene_dict(dx, False, t_rest), "granular_collapse_newtonian"),
                    t_rest, False, progress, stop_front=NEWTONIAN_STOP * FLOOR)
    writer = RunWriter(out, "granular_collapse")
    writer.snapshot(soil["solver"])
    a = H0 / L0
    try:
        law, law_id = runout_law(a)
    except FileNotFoundError:
        law, law_id = math.nan, "reference not found"
    v_ref = math.sqrt(G * H0)
    s = soil["solver"]
    result = {
        "case": "granular_collapse", "dx": dx, "particles": s.particles.n, "steps": s.steps,
        "wall_s": soil["wall_s"], "phi_deg": phi, "mu_max": mu_max, "aspect_ratio": a,
        "stable": soil["stable"] and newt["stable"], "t_rest_s": t_rest,
        "at_rest": bool(soil["speed"][-1] < REST * v_ref),
        "final_speed_ratio": float(soil["speed"][-1] / v_ref),
        "runout_m": float(soil["front"][-1]), "runout_law_m": law, "runout_law": law_id,
        **measures(soil["pos"], dx, 2, H0, DX),
        "runout_newtonian_m": float(newt["front"][-1]), "newtonian_steps": newt["solver"].steps,
        "t_newtonian_s": float(newt["times"][-1]),
        "flank_angle_deg": flank_angle(soil["pos"][:, 0], soil["pos"][:, 1], dx),
        "density_deviation_max": soil["rho_dev_max"],
        "density_deviation_max_newtonian": newt["rho_dev_max"],
        "min_z_m": min(soil["min_z"], newt["min_z"]), "out": str(out),
    }
    plt = pyplot()
    fig, ax = plt.subplots(2, 1, figsize=(9, 6))
    t_newt = result["t_newtonian_s"]
    ax[0].scatter(*newt["pos"][:, :2].T, s=2, c="tab:blue", label=f"Newtonian fluid, t = {t_newt:.2f} s")
    ax[0].scatter(*soil["pos"][:, :2].T, s=2, c="tab:red",
                  label=f"Mohr-Coulomb sand, phi = {phi:g} deg, t = {t_rest:.2f} s")
    ax[0].plot([0, L0, L0], [H0, H0, 0], "k--", lw=0.8, label="initial column")
    ax[0].axvline(law, color="g", ls=":", label="Lube et al. 2005 runout")
    ax[0].set(xlabel="x [m]", ylabel="z [m]", title="2D granular collapse, a = H0/L0 = 2",
              aspect="equal")
    ax[0].legend(fontsize=7, loc="upper right")
    ax[1].plot(soil["times"], soil["front"], "r", label="sand")
    ax[1].plot(newt["times"], newt["front"], "b", label="Newtonian")
    ax[1].axhline(law, color="g", ls=":", label="Lube et al. 2005")
    ax[1].set(xlabel="t [s]", ylabel="runout [m]")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    result["figure"] = str(save_figure(fig, out / "granular_collapse.png"))
    return result


def describe(r: dict) -> str:
    return (f"granular collapse dx={r['dx']}: {r['particles']} particles, {r['steps']} steps, "
            f"{r['wall_s']:.1f} s; {'at rest' if r['at_rest'] else 'still moving'} at "
            f"t = {r['t_rest_s']:.2f} s (max |v|/sqrt(gH0) = {r['final_speed_ratio']:.3f}); runout "
            f"{r['runout_m']:.4f} m (law {r['runout_law_m']:.4f} m; 99 % of the sand within "
            f"{r['extent_99_m']:.4f} m, edge {r['edge_m']:.4f} m; a Newtonian fluid reaches "
            f"{r['runout_newtonian_m']:.4f} m by t = {r['t_newtonian_s']:.2f} s), "
            f"flank angle {r['flank_angle_deg']:.1f} deg "
            f"(phi = {r['phi_deg']:g}), max |rho/rho0 - 1| = {r['density_deviation_max']:.4f}, "
            f"min z = {r['min_z_m']:.4f} m; figure {r['figure']}")


if __name__ == "__main__":
    print(describe(run()))
