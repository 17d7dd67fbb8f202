"""Martin & Moyce (1952) collapsing water column, n^2 = 2, a = 2.25 in (seed sec. 3.1).

A column a wide and 2a high (a = 0.05715 m) collapses in a tank 15a long. The
surge front Z = z/a (z the largest x of a water particle centre plus dx/2) against
T = t sqrt(2g/a), and the residual height H = eta/(2a) at the back wall (the level
where the kernel-summed water fraction is 1/2, one support radius h = 2.4 dx from
the wall, so no wall particle enters the sum) against tau = t sqrt(g/a), are
compared with MM's Tables 2 and 6 at the table's marks (each mark's values returned and
printed), with no time shift. Runs at the seed's 800 particles (dx = a/20) and at a/40 and
a/80: about 5 s, 25 s and 3 min. Water effects of the seed plus density diffusion (without
it the a/80 run blew up where the surge hits the far wall, at t = 0.55 s).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from coupling.validation.common import Stopwatch, pyplot, read_csv, save_figure
from sph_core.cases import A, dambreak_dict
from sph_core.output import read_timeseries
from sph_core.physics.body_force.gravity import G
from sph_core.run import run_scene
from sph_core.scene import scene_from_dict

RESOLUTIONS = (A / 20, A / 40, A / 80)  # the seed's 800 particles, then two refinements
END = 0.6  # simulated time [s]: tau = 7.9, past the last height mark (7.4)
FRONT_T_MAX = 2.5  # front compared for T <= 2.5 (gate and splash effects beyond)
SHALLOW_TAU = 3.0  # from here the column is a layer (depth ~ a tenth of its length): H Z printed


def scene_dict(dx: float, end_time: float = END) -> dict:
    d = dambreak_dict(dx, {"gravity": {}, "viscosity": {}, "xsph": {}, "density_diffusion": {}}, end_time)
    d["output"] = {"snapshot_interval": end_time / 6, "monitor_interval": 0.002}
    d["monitors"] = [
        {"name": "front", "kind": "extent", "material": "water", "axis": 0},
        {"name": "height", "kind": "surface", "material": "water", "point": [2.4 * dx]},
    ]
    return d


def compare(ts: dict, dx: float) -> dict:
    """Relative deviations of front and height from MM at the table's marks."""
    front = read_csv("martin_moyce_1952_n2-2_a2.25in_front.csv")
    height = read_csv("martin_moyce_1952_n2-2_a2.25in_height.csv")
    t = ts["time"]
    z_sim = (ts["front"] + 0.5 * dx) / A
    h_sim = ts["height"] / (2 * A)
    T_sim, tau_sim = t * math.sqrt(2 * G / A), t * math.sqrt(G / A)
    fm = (front["T"] > 0) & (front["T"] <= FRONT_T_MAX)
    hm = (height["tau"] > 0) & (height["tau"] <= tau_sim[-1])
    zf = np.interp(front["T"][fm], T_sim, z_sim)
    hf = np.interp(height["tau"][hm], tau_sim, h_sim)
    rel_f = (zf - front["Z"][fm]) / front["Z"][fm]
    rel_h = (hf - height["H"][hm]) / height["H"][hm]
    return {"front_rms_rel": float(np.sqrt(np.mean(rel_f ** 2))), "front_max_rel": float(np.max(np.abs(rel_f))),
            "front_mean_rel": float(np.mean(rel_f)),
            "height_rms_rel": float(np.sqrt(np.mean(rel_h ** 2))), "height_max_rel": float(np.max(np.abs(rel_h))),
            "front_marks": marks("T", front["T"][fm], "Z", front["Z"][fm], zf),
            "height_marks": marks("tau", height["tau"][hm], "H", height["H"][hm], hf),
            "back_to_mean_depth": back_to_mean_depth(height["tau"][hm], height["H"][hm], hf,
                                                     np.interp(height["tau"][hm], tau_sim, z_sim)),
            "_curves": (T_sim, z_sim, tau_sim, h_sim)}


def back_to_mean_depth(tau, h_mm, h_sph, z_sph) -> list[dict]:
    """H Z at the height marks: the column's area 2a^2 over the wetted length Z a is a mean
    depth 2a/Z, so H Z is the back wall's depth over the mean depth, at least 1 for a layer
    deepest at the back wall. MM's Z from their fig. 3 (None outside its range)."""
    fig3 = read_csv("martin_moyce_1952_n2-2_fig3_digitised.csv")
    big = fig3["a_in"] == 2.25
    T_fig, Z_fig = fig3["T"][big], fig3["Z"][big]
    T = np.asarray(tau) * math.sqrt(2.0)
    z_mm = np.where((T >= T_fig.min()) & (T <= T_fig.max()), np.interp(T, T_fig, Z_fig), np.nan)
    return [{"tau": float(t), "mm": None if np.isnan(z) else round(float(h * z), 3),
             "sph": round(float(hs * zs), 3)} for t, h, z, hs, zs in zip(tau, h_mm, z_mm, h_sph, z_sph)]


def marks(time_key: str, times, key: str, measured, simulated) -> list[dict]:
    """Per table mark: its time, MM's value, the run's value there."""
    return [{time_key: float(t), f"{key}_mm": float(m), f"{key}_sph": round(float(s), 4)}
            for t, m, s in zip(times, measured, simulated)]


def run_one(dx: float, out: Path, progress: bool = True, end_time: float = END) -> dict:
    scene = scene_from_dict(scene_dict(dx, end_time), "dambreak")
    with Stopwatch() as sw:
        summary = run_scene(scene, out, progress=progress)
    ts = read_timeseries(out / "timeseries.h5")
    r = {"dx": dx, "particles": summary["particles"],
         "fluid_particles": int(round(2 * A * A / dx ** 2)), "steps": summary["steps"],
         "wall_s": sw.seconds}
    r.update(compare(ts, dx))
    return r


def run(dx: float | None = None, out: str | Path = "runs/validate/dambreak", progress: bool = True,
        resolutions=RESOLUTIONS, end_time: float = END) -> dict:
    out = Path(out)
    runs = [run_one(d, out / f"dx_{d:.6f}", progress, end_time) for d in ([dx] if dx else resolutions)]
    plt = pyplot()
    front = read_csv("martin_moyce_1952_n2-2_a2.25in_front.csv")
    height = read_csv("martin_moyce_1952_n2-2_a2.25in_height.csv")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    ax[0].plot(front["T"], front["Z"], "ko", label="Martin & Moyce 1952")
    ax[1].plot(height["tau"], height["H"], "ko", label="Martin & Moyce 1952")
    for r in runs:
        T, z, tau, hh = r.pop("_curves")
        lab = f"SPH {r['fluid_particles']} particles"
        ax[0].plot(T, z, label=lab)
        ax[1].plot(tau, hh, label=lab)
    ax[0].set(xlabel=r"$T = t\sqrt{2g/a}$", ylabel="Z = z/a", xlim=(0, 3.2), ylim=(1, 4), title="surge front")
    ax[1].set(xlabel=r"$\tau = t\sqrt{g/a}$", ylabel=r"H = $\eta$/2a", xlim=(0, 8), ylim=(0, 1.05),
              title="column height")
    for a_ in ax:
        a_.legend()
        a_.grid(alpha=0.3)
    fig.tight_layout()
    fig_path = save_figure(fig, out / "dambreak.png")
    return {"case": "dambreak", "runs": runs, "figure": str(fig_path)}


def describe(r: dict) -> str:
    lines = ["dambreak (Martin & Moyce, no time shift): dx, particles, steps, wall s, "
             "front rms/max rel (T<=2.5), height rms/max rel"]
    for x in r["runs"]:
        lines.append(f"  {x['dx']:.6f} {x['particles']:6d} {x['steps']:6d} {x['wall_s']:7.1f}  "
                     f"front {100 * x['front_rms_rel']:.1f}% / {100 * x['front_max_rel']:.1f}%  "
                     f"height {100 * x['height_rms_rel']:.1f}% / {100 * x['height_max_rel']:.1f}%")
        lines.append("    height per mark (tau: rel): " + ", ".join(
            f"{m['tau']:.2f}: {100 * (m['H_sph'] / m['H_mm'] - 1):+.1f}%" for m in x["height_marks"]))
        lines.append("    back-wall over mean depth H*Z (tau: MM / SPH): " + ", ".join(
            f"{m['tau']:.2f}: {m['mm']} / {m['sph']}" for m in x["back_to_mean_depth"] if m["tau"] >= SHALLOW_TAU))
    lines.append(f"  figure {r['figure']}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(describe(run()))
