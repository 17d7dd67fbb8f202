"""Soil results as the particle spacing shrinks (issue #26; docs/accuracy-cost.md): the 2D
granular collapse, the 3D sand column and the 2D unberthing scour, each at several spacings,
for each soil law (the seed's Mohr-Coulomb of eq. 14 and mu(I)), and the value they tend to.

- candidate(): the seed's set-up of a collapse with one change (a diagnosis candidate or the
  other soil law); one(): a collapse run to rest, its runout, height and flank angle.
- unberthing(): the coupled 2D unberthing at a spacing, its largest scour at 0.5, 2 and 5 m.
- richardson(): the value at dx -> 0 and the observed order from three spacings, f = f0 + C dx^p.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from coupling.validation import granular_collapse as gc
from coupling.validation import sand_column as sc
from coupling.validation.deposit import distances, measures, thickness, volume_extent
from sph_core.scene import scene_from_dict

ROOT = Path(__file__).resolve().parents[2]  # the repository
FRONT_TIMES = (0.1, 0.2, 0.3, 0.4, 0.5)  # [s]: the front at these times, whatever the stopping rule
CANDIDATES = ("seed", "mu_max_3000", "mach_0.035", "dynamic_walls", "extrapolated_wall_stress", "support_3", "mu_i")
LAWS = {"mohr-coulomb": "seed", "mu-i": "mu_i"}  # soil law -> its candidate
UNBERTHING = ROOT / "scenes" / "unberthing_2d.toml"
PROBES = ("scour_x0_5", "scour_x2", "scour_x5")  # its scour monitors, 0.5, 2 and 5 m from the quay
ORDER_RANGE = (0.05, 8.0)  # observed orders searched


def known(name: str) -> bool:
    """A candidate, or candidates joined by "+" (each change applied in turn)."""
    return all(part in CANDIDATES for part in name.split("+"))


def candidate(name: str, dx: float, case: str = "granular") -> dict:
    """The scene of a collapse ("granular": 2D, "sand-column": 3D) at dx with one change:
    seed (none); mu_max_3000 (the cap of eq. 14 at 3000 Pa s: less creep below yield);
    mach_0.035 (c twice as high: less acoustic noise in p sin Phi); dynamic_walls (the floor
    keeps its own density instead of taking the soil's pressure); extrapolated_wall_stress (the
    floor takes the soil's stress carried to it by its gradient: the basal friction); support_3
    (kernel support 3 dx); mu_i (the mu(I) law, physics/soil/mu_i.py). Changes joined by "+"
    (mu_max_3000+dynamic_walls) are applied together."""
    d = gc.scene_dict(dx) if case == "granular" else sc.scene_dict(dx)
    for part in name.split("+"):
        _apply(d, part)
    return d


def _apply(d: dict, name: str) -> None:
    if name == "mu_max_3000":
        d["materials"][0]["max_viscosity"] = 3000.0
    elif name == "mach_0.035":
        d["sound"] = {"mach": 0.035}
    elif name == "dynamic_walls":
        d["boundary"] = {"walls": "dynamic"}
    elif name == "extrapolated_wall_stress":
        d["boundary"] = {"wall_stress": "extrapolated"}
    elif name == "support_3":
        d["scene"]["support"] = 3.0
    elif name == "mu_i":
        d["effects"]["soil"] = {"model": "mu-i"}
    elif name != "seed":
        raise ValueError(f"no candidate {name!r} (candidates: {', '.join(CANDIDATES)})")


def edge_bin(case: str) -> float:
    """The bins of a case's deposit thickness (deposit.edge) [m]: its seed spacing."""
    return gc.DX if case == "granular" else sc.EDGE_BIN


def kept_run(path: Path) -> tuple[str, str, float, np.ndarray]:
    """(case, candidate, dx, deposit positions) of a run kept by one(keep=...)."""
    case, name = Path(path).stem.rsplit("_dx", 1)[0].split("_", 1)  # <case>_<candidate>_dx<dx>
    with np.load(path) as f:
        return case, name, float(f["dx"]), f["pos"]


def dim_of(case: str) -> int:
    return 2 if case == "granular" else 3


def deposit_measures(case: str, dx: float, pos: np.ndarray) -> dict:
    """A case's deposit: its farthest particle (+ dx/2), volume extents and edge (deposit.measures)."""
    farthest, height = (gc.front_2d, gc.H0) if case == "granular" else (sc.radial_front, sc.H0)
    return {"farthest_m": farthest(pos, dx), **measures(pos, dx, dim_of(case), height, edge_bin(case))}


def profile_figure(kept: list[Path], out: Path) -> Path:
    """The deposits' thickness against distance (on the bins of edge_bin()) of the runs kept by
    one(keep=...) in `kept`: a panel per case and candidate, a line per dx."""
    from coupling.report.plotting import pyplot, save_figure

    runs = {}
    for path in kept:
        case, name, dx, pos = kept_run(path)
        runs.setdefault((case, name), []).append((dx, pos))
    try:
        laws = sc.laws()
    except FileNotFoundError:  # ../shared/reference not beside the repository
        laws = {}
    plt = pyplot()
    fig, axes = plt.subplots(1, len(runs), figsize=(4.5 * len(runs), 3.6), squeeze=False)
    for ax, ((case, name), members) in zip(axes[0], sorted(runs.items())):
        width = edge_bin(case)
        for dx, pos in sorted(members, reverse=True):
            inner, h = thickness(distances(pos, dim_of(case)), dx, dim_of(case), width)
            ax.stairs(1e3 * h, np.append(inner, inner[-1] + width), label=f"dx = {1e3 * dx:.3g} mm")
        if case == "sand-column" and "lube2004_runout_high" in laws:
            ax.axvline(laws["lube2004_runout_high"], color="k", ls="--", lw=0.8, label="Lube et al. 2004 runout")
        ax.set(title=f"{case}, {name}", xlabel="distance [m]", ylabel="mean deposit thickness [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, out)


def one(name: str, dx: float, case: str = "granular", keep: Path | None = None) -> dict:
    """A collapse run until it settles or comes to rest (granular_collapse.collapse): its runout
    (the farthest particle, the volume extents, the edge), height, flank angle, front at
    FRONT_TIMES, cost. With `keep` (a folder), the deposit, the front over time and the sand at
    FRONT_TIMES go to keep/<case>_<name>_dx<dx>.npz."""
    scene = scene_from_dict(candidate(name, dx, case), f"{case} {name} dx={dx}")
    at = {}

    def record(t, front, speed, pos):
        for ft in FRONT_TIMES:
            if abs(t - ft) < 1e-6:
                at[ft] = pos.copy()

    t0 = time.perf_counter()
    if case == "granular":
        r = gc.collapse(scene, gc.END, True, False, settle_s=0.1, on_chunk=record)
    else:
        r = gc.collapse(scene, sc.END, True, False, height=sc.H0, front_of=sc.radial_front, settle_s=sc.SETTLE_S,
                        on_chunk=record)
    pos, times, front = r["pos"], r["times"], r["front"]
    up = scene.dim - 1
    if keep is not None:
        Path(keep).mkdir(parents=True, exist_ok=True)
        np.savez(Path(keep) / f"{case}_{name}_dx{dx:g}.npz", dx=dx, pos=pos, times=times, front=front,
                 **{f"pos_t{t:g}": v for t, v in at.items()})
    shape = ({"height_m": float(pos[:, 1].max() + 0.5 * dx), "flank_angle_deg": gc.flank_angle(pos[:, 0], pos[:, 1], dx)}
             if case == "granular" else {**sc.deposit(pos, dx), "runout_sector_mean_m": sc.sector_runout(pos, dx)})
    return {"case": case, "candidate": name, "dx": dx, "particles": r["solver"].particles.n,
            "steps": r["solver"].steps, "wall_s": round(time.perf_counter() - t0, 1), "stopped": r["stopped"],
            "t_end": float(times[-1]), "runout_m": float(front[-1]),
            **{k: v for k, v in deposit_measures(case, dx, pos).items() if k != "farthest_m"},
            **shape, "lowest_m": float(pos[:, up].min()),
            "front_at": {f"{t:g}": float(np.interp(t, times, front)) if t <= times[-1] else None for t in FRONT_TIMES},
            "extent_99_at": {f"{t:g}": volume_extent(distances(v, scene.dim), 0.99) for t, v in at.items()},
            "stable": r["stable"], "rho_dev_max": r["rho_dev_max"]}


def unberthing(dx: float, law: str = "mohr-coulomb", until: float | None = None) -> dict:
    """The coupled 2D unberthing (scenes/unberthing_2d.toml) at dx with a soil law: the largest
    scour over the run at 0.5, 2 and 5 m from the quay, and its cost."""
    from coupling.cosim import cosim_from_dict, run_cosim, with_run_options
    from sph_core.schema import read_toml

    data = with_run_options(read_toml(UNBERTHING), str(UNBERTHING), until=until, dx=dx)
    if law != "mohr-coulomb":
        data["components"]["fluid"]["set"] = {"effects.soil.model": law}
    cosim = cosim_from_dict(data, str(UNBERTHING), UNBERTHING.parent)
    t0 = time.perf_counter()
    series = run_cosim(cosim)
    solver = cosim.components["fluid"].solver
    return {"case": "unberthing", "law": law, "dx": dx, "particles": solver.particles.n, "steps": solver.steps,
            "wall_s": time.perf_counter() - t0,
            **{f"{p}_m": float(np.nanmax(series[f"fluid.{p}"])) for p in PROBES}}


def richardson(dxs, values) -> tuple[float, float]:
    """(f0, p) of f = f0 + C dx^p through three (dx, f): the value at dx -> 0 and the observed
    order; (nan, nan) where the differences change sign (no monotone convergence) or the order
    lies outside ORDER_RANGE."""
    (h1, f1), (h2, f2), (h3, f3) = sorted(zip(dxs, values), reverse=True)[:3]  # coarse to fine
    d12, d23 = f1 - f2, f2 - f3
    if d12 == 0.0 or d23 == 0.0 or (d12 > 0) != (d23 > 0):
        return math.nan, math.nan
    gap = lambda p: (h1 ** p - h2 ** p) / (h2 ** p - h3 ** p) - d12 / d23  # noqa: E731
    lo, hi = ORDER_RANGE
    if gap(lo) * gap(hi) > 0:
        return math.nan, math.nan
    p = brentq(gap, lo, hi)
    c = d12 / (h1 ** p - h2 ** p)
    return f1 - c * h1 ** p, p
