"""`kolk study accuracy`: error against a reference next to wall time, across resolutions and
coupling steps (docs/accuracy-cost.md):

- hydrostatic pressure (analytic rho0 g (H - dx/2)): particle spacing dx;
- Martin & Moyce dam break (experiment, front Z(T), RMS relative error): dx;
- Couette flow, case 2 (analytic v = A r + B / r, largest profile error): dx;
- wave generation, the short wave (linear wavemaker theory, |H / H_target - 1| at the gauge): dx;
- the ship's sway ODE (the tanh closed form of eq. 21 under constant thrust): RK4 substep;
- the coupled ship pushing an SPH piston (tests/data/ship_piston.toml) against the same run with a
  macro step ten times smaller than the smallest: macro step H;
- soil (coupling.validation.soil_convergence), for each soil law: the 2D granular collapse's and
  the 3D sand column's deposit edge, runout (farthest particle), height and flank angle, the
  2D unberthing's largest scour at 0.5, 2 and 5 m; no reference but the value they tend to
  (Richardson, from the three spacings), and the error is against that.

For each point: the parameter, particles, steps, wall seconds and the error; the observed order
is the least-squares slope of log(error) against log(parameter). Writes accuracy.csv,
accuracy.md and accuracy.png (error against wall time, log-log) in the output folder.
"""
from __future__ import annotations

import csv
import io
import math
import time
import tomllib
from pathlib import Path

import numpy as np

from coupling.validation import couette, dambreak, hydrostatic, wave_tank
from coupling.validation.common import pyplot, save_figure
from sph_core.cases import A
from sph_core.atomic import atomic_write_text

ROOT = Path(__file__).resolve().parents[2]  # the repository
FULL = {"hydrostatic": (0.04, 0.02, 0.01), "dambreak": (A / 10, A / 20, A / 40),
        "couette": (0.05, 0.035, 0.025), "waves": (0.2, 0.141, 0.1),
        "ship": (40.0, 20.0, 10.0, 5.0), "coupling": (0.04, 0.02, 0.01)}
QUICK = {"hydrostatic": (0.08, 0.057, 0.04), "dambreak": (A / 8, A / 11, A / 16),
         "couette": (0.1, 0.07, 0.05), "waves": (0.2, 0.17, 0.14),  # the tank's walls cover its support to dx 0.2
         "ship": (40.0, 20.0, 10.0, 5.0), "coupling": (0.04, 0.02, 0.01)}
HYDROSTATIC_END = {False: 2.0, True: 1.0}  # [s] (full, quick)
# soil cases: spacings [m] (full, quick); the full sand column takes hours (docs/accuracy-cost.md)
FULL.update({"granular-collapse": (0.004, 0.00283, 0.002), "sand-column": (0.005, 1 / 300, 0.0025),
             "unberthing": (0.8, 0.4, 0.2)})
QUICK.update({"granular-collapse": (0.008, 0.0057, 0.004), "sand-column": (0.0075, 0.006, 0.005),
              "unberthing": (0.8, 0.57, 0.4)})
# the first is the one whose error is plotted: the deposit's edge (coupling.validation.deposit)
SOIL_QUANTITIES = {"granular-collapse": ("edge_m", "runout_m", "extent_99_m", "height_m", "flank_angle_deg"),
                   "sand-column": ("edge_m", "runout_m", "runout_sector_mean_m", "extent_99_m", "height_m",
                                   "flank_angle_deg"),
                   "unberthing": ("scour_x0_5_m", "scour_x2_m", "scour_x5_m")}


def point(param: str, value: float, particles: int, steps: int, wall_s: float, error: float) -> dict:
    return {"param": param, "value": float(value), "particles": int(particles), "steps": int(steps),
            "wall_s": float(wall_s), "error": float(error)}


def hydrostatic_points(values, out: Path, quick: bool) -> list[dict]:
    pts = []
    for dx in values:
        r = hydrostatic.run(dx=dx, out=out / f"hydrostatic_dx{dx:g}", progress=False, end_time=HYDROSTATIC_END[quick])
        pts.append(point("dx", dx, r["particles"], r["steps"], r["wall_s"], abs(r["bottom_pressure_error"])))
    return pts


def dambreak_points(values, out: Path, quick: bool) -> list[dict]:
    pts = []
    for dx in values:
        r = dambreak.run_one(dx, out / f"dambreak_dx{dx:.6f}", progress=False)
        pts.append(point("dx", dx, r["particles"], r["steps"], r["wall_s"], r["front_rms_rel"]))
    return pts


def couette_points(values, out: Path, quick: bool) -> list[dict]:
    w1, w2 = couette.CASES[1]
    pts = []
    for dx in values:
        r = couette.run_case(w1, w2, dx, out / f"couette_dx{dx:g}", False, couette.END)
        pts.append(point("dx", dx, r["particles"], r["steps"], r["wall_s"], r["max_profile_error"]))
    return pts


def wave_points(values, out: Path, quick: bool) -> list[dict]:
    pts = []
    for dx in values:
        r = wave_tank.run_wave("short", dx, out / "waves", progress=False)
        pts.append(point("dx", dx, r["particles"], r["steps"], r["wall_s"], abs(r["H_error"])))
    return pts


def ship_points(values, out: Path, quick: bool) -> list[dict]:
    """RK4 substep h [s] of the sway ODE over 600 s at constant full thrust, against v_inf tanh(t / tau)."""
    from ship_dynamics import ShipParameters
    from ship_dynamics.power import RATED_POWER
    from ship_dynamics.sway import SwayState, advance_sway, terminal_velocity, thruster_thrust, time_constant

    pts = []
    for h in values:
        params = ShipParameters(max_substep=h)
        power = RATED_POWER
        thrust = thruster_thrust(params, power)
        v_inf, tau = terminal_velocity(params, thrust), time_constant(params, thrust)
        state, t, err = SwayState(0.0, 0.0), 0.0, 0.0
        t0 = time.perf_counter()
        for _ in range(15):  # macro steps of 40 s
            state = advance_sway(params, state, t, 40.0, lambda _t: power)
            t += 40.0
            err = max(err, abs(state.velocity - v_inf * math.tanh(t / tau)) / v_inf)
        pts.append(point("substep_s", h, 0, round(600.0 / h), time.perf_counter() - t0, err))
    return pts


def coupling_points(values, out: Path, quick: bool) -> list[dict]:
    """Macro step H of the ship pushing the SPH piston; error: the largest difference of the ship's
    velocity from the run at min(values) / 10, relative to its largest value."""
    from coupling.cosim import cosim_from_dict, run_cosim

    path = ROOT / "tests" / "data" / "ship_piston.toml"

    def run(H):
        data = tomllib.loads(path.read_text())
        data["coupling"]["macro_step"] = H
        cosim = cosim_from_dict(data, str(path), path.parent)
        t0 = time.perf_counter()
        series = run_cosim(cosim)
        solver = cosim.components["sph"].solver
        return series, time.perf_counter() - t0, solver.particles.n, solver.steps

    ref, *_ = run(min(values) / 10)
    key = "ship.velocity->sph.piston.speed"
    pts = []
    for H in values:
        series, wall, n, steps = run(H)
        v_ref = np.interp(series["time"], ref["time"], ref[key])
        err = float(np.max(np.abs(series[key] - v_ref)) / np.max(np.abs(ref[key])))
        pts.append(point("macro_step_s", H, n, steps, wall, err))
    return pts


def soil_points(case: str):
    """The points of a soil case for each soil law: (law, points with the quantities at each dx;
    error: the first quantity's distance from its extrapolated value, relative)."""
    from coupling.validation import soil_convergence as soil

    def run(values, out: Path, quick: bool) -> list[dict]:
        entries = []
        for law, name in soil.LAWS.items():
            runs = [soil.unberthing(dx, law) if case == "unberthing" else
                    soil.one(name, dx, "granular" if case == "granular-collapse" else case) for dx in values]
            limits = {q: soil.richardson(values, [r[q] for r in runs]) for q in SOIL_QUANTITIES[case]}
            first = SOIL_QUANTITIES[case][0]
            f0 = limits[first][0]
            pts = [{**point("dx", r["dx"], r["particles"], r["steps"], r["wall_s"],
                            abs(r[first] - f0) / abs(f0) if math.isfinite(f0) else math.nan),
                    "quantities": {q: r[q] for q in SOIL_QUANTITIES[case]}} for r in runs]
            entries.append((law, pts, limits))
        return entries
    return run


CASES = {
    "hydrostatic": ("analytic rho0 g (H - dx/2)", hydrostatic_points),
    "dambreak": ("Martin & Moyce 1952, front Z(T), RMS", dambreak_points),
    "couette": ("analytic, case 2 (omega1 = 0, omega2 = 10 rad/s), max profile error", couette_points),
    "waves": ("linear wavemaker theory, short wave H at 14 m", wave_points),
    "ship": ("closed form v_inf tanh(t / tau) of eq. 21", ship_points),
    "coupling": ("the same coupled run at a macro step ten times smaller", coupling_points),
    "granular-collapse": ("extrapolated deposit edge (dx -> 0)", soil_points("granular-collapse")),
    "sand-column": ("extrapolated deposit edge (dx -> 0)", soil_points("sand-column")),
    "unberthing": ("extrapolated largest scour at 0.5 m (dx -> 0)", soil_points("unberthing")),
}


DEFAULT_CASES = ("hydrostatic", "dambreak", "couette", "waves", "ship", "coupling")  # the soil cases are asked for


def order(points: list[dict]) -> float:
    x = np.log([p["value"] for p in points])
    y = np.log([max(p["error"], 1e-300) for p in points])
    return float(np.polyfit(x, y, 1)[0]) if len(points) > 1 else math.nan


def run(out: str | Path = "runs/study/accuracy", quick: bool = False, cases=None) -> dict:
    out = Path(out)
    grid = QUICK if quick else FULL
    results = []
    for name in cases or DEFAULT_CASES:
        reference, fn = CASES[name]
        got = fn(grid[name], out, quick)
        if name in SOIL_QUANTITIES:
            for law, pts, limits in got:
                results.append({"name": f"{name} ({law})", "reference": reference, "points": pts,
                                "order": limits[SOIL_QUANTITIES[name][0]][1],
                                "limits": {q: {"value": v, "order": p, "spread": spread([x["quantities"][q] for x in pts])}
                                           for q, (v, p) in limits.items()}})
        else:
            results.append({"name": name, "reference": reference, "points": got, "order": order(got)})
    files = _write(out, results)
    return {"case": "accuracy", "quick": quick, "cases": results, **files}


def _write(out: Path, results: list[dict]) -> dict:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["case", "param", "value", "particles", "steps", "wall_s", "error"])
    md = ["| case | reference | parameter | particles | steps | wall s | error | observed order |",
          "|---|---|---|---|---|---|---|---|"]
    for c in results:
        for k, p in enumerate(c["points"]):
            w.writerow([c["name"], p["param"], f"{p['value']:.6g}", p["particles"], p["steps"],
                        f"{p['wall_s']:.4g}", f"{p['error']:.6g}"])
            md.append(f"| {c['name'] if k == 0 else ''} | {c['reference'] if k == 0 else ''} | "
                      f"{p['param']} = {p['value']:.4g} | {p['particles']:,} | {p['steps']:,} | {p['wall_s']:.3g} | "
                      f"{p['error']:.3g} | {'%.2f' % c['order'] if k == 0 else ''} |")
    md += soil_table(results)
    atomic_write_text(out / "accuracy.csv", buf.getvalue())
    atomic_write_text(out / "accuracy.md", "\n".join(md) + "\n")
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for c in results:
        t = [max(p["wall_s"], 1e-6) for p in c["points"]]
        e = [max(p["error"], 1e-16) for p in c["points"]]
        ax.loglog(t, e, "o-", label=f"{c['name']} (order {c['order']:.2f} in {c['points'][0]['param']})")
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("error against the reference")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    figure = save_figure(fig, out / "accuracy.png")
    return {"table": str(out / "accuracy.md"), "csv": str(out / "accuracy.csv"), "figure": str(figure)}


def soil_table(results: list[dict]) -> list[str]:
    """Markdown rows of the soil cases: each quantity at each dx, its extrapolated value and order."""
    soil = [c for c in results if "limits" in c]
    if not soil:
        return []
    md = ["", "| soil case | quantity | coarse (dx [m]) | middle | fine | spread | extrapolated | observed order "
          "| wall s |", "|---|---|---|---|---|---|---|---|---|"]
    for c in soil:
        wall = ", ".join(f"{p['wall_s']:.3g}" for p in c["points"])
        for q, lim in c["limits"].items():
            values = [p["quantities"][q] for p in c["points"]]
            cells = " | ".join(f"{v:.4g} ({p['value']:.4g})" for v, p in zip(values, c["points"]))
            md.append(f"| {c['name']} | {q} | {cells} | {spread(values):.1%} | {lim['value']:.4g} | "
                      f"{lim['order']:.2f} | {wall} |")
    return md


def spread(values) -> float:
    """(largest - smallest) / |mean|: how far apart the spacings' values are, extrapolated or not."""
    return float((max(values) - min(values)) / abs(np.mean(values)))


def describe(r: dict) -> str:
    lines = [f"accuracy against cost ({'quick' if r['quick'] else 'full'}):"]
    for c in r["cases"]:
        pts = ", ".join(f"{p['param']} {p['value']:.3g}: error {p['error']:.3g} in {p['wall_s']:.3g} s"
                        for p in c["points"])
        lines.append(f"  {c['name']} (order {c['order']:.2f}): {pts}")
    lines += [f"table: {r['table']}", f"figure: {r['figure']}"]
    return "\n".join(lines)


if __name__ == "__main__":
    print(describe(run()))
