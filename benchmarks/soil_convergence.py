"""Which numerical choice carries the dx-dependence of a soil collapse (issue #26): the 2D
granular collapse (coupling.validation.granular_collapse) or the 3D sand column
(coupling.validation.sand_column) at several spacings, once per candidate, each a change of
the seed's set-up. Prints one JSON line per run:

    python benchmarks/soil_convergence.py [--case granular|sand-column] [--dx 0.004,0.00283,0.002]
                                          [--only seed,mu_max_3000]

Candidates: seed (as the validation runs it); mu_max_3000 (the cap of eq. 14 three times
higher: less creep below yield); mach_0.035 (c twice as high: less acoustic noise in the
p sin(phi) term); dynamic_walls (the floor's particles keep their own density, instead of
the default generalised walls that take the fluid's pressure); extrapolated_wall_stress (the
floor takes the soil's stress carried to it by its gradient: the basal friction); support_3 (kernel support 3 dx instead of
the default, more neighbours across the column); mu_i (the mu(I) rheology of Jop et al. 2006).
Each run's front over time is printed too, so a stopping rule's share can be read at fixed t.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from coupling.validation import granular_collapse as gc
from coupling.validation import sand_column as sc
from sph_core.scene import scene_from_dict

FRONT_TIMES = (0.1, 0.2, 0.3, 0.4, 0.5)  # [s]: the front at these times, whatever the stopping rule


def candidate(name: str, dx: float, case: str = "granular") -> dict:
    d = gc.scene_dict(dx) if case == "granular" else sc.scene_dict(dx)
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
        raise SystemExit(f"no candidate {name}")
    return d


CANDIDATES = ("seed", "mu_max_3000", "mach_0.035", "dynamic_walls", "extrapolated_wall_stress", "support_3", "mu_i")


def one(name: str, dx: float, case: str = "granular") -> dict:
    scene = scene_from_dict(candidate(name, dx, case), f"{case} {name} dx={dx}")
    t0 = time.perf_counter()
    if case == "granular":
        r = gc.collapse(scene, gc.END, True, False, settle_s=0.1)
    else:
        r = gc.collapse(scene, sc.END, True, False, height=sc.H0, front_of=sc.radial_front, settle_s=sc.SETTLE_S)
    pos = r["pos"]
    times, front = r["times"], r["front"]
    up = scene.dim - 1
    shape = ({"height_m": float(pos[:, 1].max() + 0.5 * dx), "flank_deg": gc.flank_angle(pos[:, 0], pos[:, 1], dx)}
             if case == "granular" else {**sc.deposit(pos, dx), "runout_sector_mean_m": sc.sector_runout(pos, dx)})
    return {"case": case, "candidate": name, "dx": dx, "particles": r["solver"].particles.n, "steps": r["solver"].steps,
            "wall_s": round(time.perf_counter() - t0, 1), "stopped": r["stopped"], "t_end": float(times[-1]),
            "runout_m": float(front[-1]), **shape, "lowest_m": float(pos[:, up].min()),
            "front_at": {f"{t:g}": float(np.interp(t, times, front)) if t <= times[-1] else None for t in FRONT_TIMES},
            "stable": r["stable"], "rho_dev_max": r["rho_dev_max"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", choices=("granular", "sand-column"), default="granular")
    ap.add_argument("--dx", help="spacings [m], comma-separated (default 0.004,0.00283,0.002; sand-column 0.005)")
    ap.add_argument("--only", default=",".join(CANDIDATES))
    args = ap.parse_args()
    dxs = args.dx or ("0.004,0.00283,0.002" if args.case == "granular" else "0.005")
    for name in args.only.split(","):
        for dx in map(float, dxs.split(",")):
            print(json.dumps(one(name, dx, args.case)), flush=True)


if __name__ == "__main__":
    main()
