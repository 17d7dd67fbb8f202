"""Numerical wave tank (seed sec. 4.2, table 1) against linear wavemaker theory.

The coupled scenes scenes/wave_tank/{long,short}_wave.toml: a flap paddle component (waves/,
hinged at the bed, stroke from the flap transfer function for the target height, half-cosine
ramp over 2 periods for the short wave, 1 for the long one, so that two long waves pass the gauge
before the run ends at 37.5 s) drives the flap wall particles of the SPH tank (scenes/wave_tank/tank.toml:
3.0 m of water, 40 m of flat bed to a 1:5 beach under a damping zone, the pressure force with
the kernel gradient correction: see the scene's header) through the coupling.

Gauge: the kernel-summed free-surface level above the gauge's x (sph_core.monitors,
sph_core.levels: the height where sum_j V_j W reaches 1/2), recorded every macro step (T/100);
eta is its rise over the level at t = 0. The long wave's gauge is at x = 39.5 m (1.01
wavelengths, the only place one to two wavelengths from the paddle in a 40 m tank), the short
wave's at x = 14 m (1.49 wavelengths).

Measured height and period: zero up-crossing analysis of eta minus its mean over the window,
which opens half a period after the fully ramped wave reaches the gauge (ramp time + x / c_g + T/2)
and closes at the end of the run; H is the mean crest-to-trough height of the complete waves
in it, T the mean interval between up-crossings (linearly interpolated). The long wave's gauge
sits at the beach toe, where what the beach reflects is back before the ramped wave has passed:
its H is the incident height from the gauges at 30 and 39.5 m (0.24 wavelengths apart,
waves.reflection: Goda & Suzuki 1976) over the same window, the reflection coefficient beside
it, and the gauge's own zero-crossing height is kept as gauge_zero_crossing_H. Linear theory in the
plots: eta = H/2 r(t - x/c_g) cos(omega t - phase), r the paddle's ramp, with the phase fitted
to the measured signal over the window (amplitude and period are theory's).
"""
from __future__ import annotations

import cmath
import math
from pathlib import Path

import numpy as np

from coupling.cosim import cosim_from_dict, run_cosim
from coupling.validation.common import Stopwatch, load_run_files, pyplot, save_figure, save_run_files
from sph_core.atomic import atomic_write_json
from sph_core.schema import SceneError, UsageError, read_toml
from waves.dispersion import group_velocity
from waves.paddle import half_cosine_ramp
from waves.reflection import harmonic_amplitude, separate

SCENES = Path(__file__).resolve().parents[2] / "scenes" / "wave_tank"
# name -> (coupled scene, gauge monitor, gauge x [m], the second gauge of a reflection analysis or None)
WAVES = {"short": ("short_wave.toml", "gauge_x14", 14.0, None),
         "long": ("long_wave.toml", "gauge_x39_5", 39.5, ("gauge_x30", 30.0))}
RESOLUTIONS = (0.1, 0.05)  # the coarse one, then the seed's [m]
WINDOW_MARGIN = 0.5  # periods between the fully ramped wave's arrival and the window [-]
H_TOLERANCE = 0.10  # |measured / target - 1| for the wave height
T_TOLERANCE = 0.02  # and for the period


def coupled_scene(wave: str, dx: float, end_time: float | None = None):
    """The wave's coupled scene with the tank at spacing dx (and an optional shorter end)."""
    path = SCENES / WAVES[wave][0]
    data = read_toml(path)
    data["components"]["fluid"]["dx"] = dx
    if end_time is not None:
        data["coupling"]["end_time"] = end_time
    return cosim_from_dict(data, str(path), path.parent)


def zero_crossing(t: np.ndarray, eta: np.ndarray) -> tuple[float, float, int]:
    """(mean height, mean period, number of waves) of the complete zero up-crossing waves of
    eta about its mean; nan, nan, 0 with fewer than one."""
    e = eta - eta.mean()
    up = np.flatnonzero((e[:-1] < 0.0) & (e[1:] >= 0.0))
    if up.size < 2:
        return math.nan, math.nan, 0
    tc = t[up] - e[up] * (t[up + 1] - t[up]) / (e[up + 1] - e[up])
    heights = [e[a:b + 1].max() - e[a:b + 1].min() for a, b in zip(up[:-1], up[1:])]
    return float(np.mean(heights)), float(np.mean(np.diff(tc))), len(heights)


def rise(series: dict, monitor: str) -> np.ndarray:
    """A gauge's level over its level at t = 0."""
    level = series[f"fluid.{monitor}"]
    return level - level[0]


def run_wave(wave: str, dx: float, out: Path, progress: bool = True, end_time: float | None = None) -> dict:
    cosim = coupled_scene(wave, dx, end_time)
    paddle = cosim.components["paddle"]
    solver = cosim.components["fluid"].solver
    w = paddle.motion
    _, gauge, x_g, pair = WAVES[wave]
    target = cosim_target(cosim)
    with Stopwatch() as clock:
        series = run_cosim(cosim, out=out / f"{wave}_dx{dx:g}", progress=progress)
    t = series["time"]
    eta = rise(series, gauge)
    period, height, depth = target["period"], target["height"], target["depth"]
    cg = float(group_velocity(period, depth))
    start = w.ramp_time + x_g / cg + WINDOW_MARGIN * period
    window = (t >= start) & np.isfinite(eta)
    h_gauge, t_meas, n_waves = zero_crossing(t[window], eta[window]) if window.sum() > 2 else (math.nan,) * 2 + (0,)
    h_meas, reflection, method = h_gauge, None, "mean zero up-crossing height at the gauge"
    if pair is not None and n_waves:
        other = rise(series, pair[0])
        sep = separate(t[window], other[window], eta[window], pair[1], x_g, period, depth)
        h_meas, reflection = sep.incident_height, sep.reflection_coefficient
        method = (f"incident height: Goda & Suzuki separation of the gauges at x = {pair[1]:g} and "
                  f"{x_g:g} m ({sep.spacing_over_wavelength:.2f} wavelengths apart)")
    omega = 2.0 * math.pi / period
    # A cos(omega t - phase) = Re[|A| exp(i (omega t - phase))]: phase = -arg A
    phase = -cmath.phase(harmonic_amplitude(t[window], eta[window], omega)) if n_waves else 0.0
    ramp, _ = half_cosine_ramp(t - x_g / cg, w.ramp_time)
    theory = 0.5 * height * ramp * np.cos(omega * t - phase)
    p = solver.particles
    fluid = p.group < 0
    rho_dev = float(np.abs(p.rho[fluid] / 1000.0 - 1.0).max())
    return {"name": wave, "dx": dx, "particles": int(p.n), "steps": int(solver.steps),
            "wall_s": clock.seconds, "target_H": height, "measured_H": h_meas,
            "H_error": h_meas / height - 1.0, "H_method": method, "gauge_zero_crossing_H": h_gauge,
            "reflection_coefficient": reflection, "target_T": period, "measured_T": t_meas,
            "T_error": t_meas / period - 1.0, "gauge_x": x_g, "window_s": [start, float(t[-1])],
            "waves_counted": n_waves, "max_density_deviation": rho_dev,
            "finite": solver.non_finite() == 0, "particles_removed": solver.removed,
            "_series": (t, eta, theory)}


def cosim_target(cosim) -> dict:
    """The paddle's wave: depth, height, period [SI]."""
    w = cosim.components["paddle"].wave
    return {"depth": w.depth, "height": w.height, "period": w.period}


def plot(runs: list[dict], out: Path) -> list[str]:
    plt = pyplot()
    figures = []
    for wave in WAVES:
        mine = [r for r in runs if r["name"] == wave]
        if not mine:
            continue
        fig, axes = plt.subplots(len(mine), 1, figsize=(10, 3.2 * len(mine)), squeeze=False)
        for ax, r in zip(axes[:, 0], mine):
            t, eta, theory = r["_series"]
            ax.plot(t, theory, "k--", lw=1, label="linear theory (phase fitted)")
            ax.plot(t, eta, "C0", lw=1.2, label=f"SPH gauge, dx = {r['dx']:g} m")
            ax.axvspan(*r["window_s"], color="0.9", zorder=0, label="analysis window")
            ax.set_ylabel("eta [m]")
            what = "incident H" if r.get("reflection_coefficient") is not None else "H"
            ax.set_title(f"{wave} wave at x = {r['gauge_x']:g} m: {what} {r['measured_H']:.3f} m "
                         f"({100 * r['H_error']:+.1f} %), T {r['measured_T']:.3f} s ({100 * r['T_error']:+.1f} %)")
            ax.legend(loc="lower left", fontsize=8)
        axes[-1, 0].set_xlabel("t [s]")
        fig.tight_layout()
        figures.append(str(save_figure(fig, out / f"gauge_{wave}.png")))
    return figures


def save_run(r: dict, folder: Path) -> None:
    """A finished run's figures (result.json) and gauge signals (gauge.npz) in its own folder."""
    t, eta, theory = r["_series"]
    save_run_files(folder / "result.json", {k: v for k, v in r.items() if k != "_series"},
                   folder / "gauge.npz", {"t": t, "eta": eta, "theory": theory})


def load_runs(out: Path) -> list[dict]:
    """Every finished run under `out`, from this or an earlier invocation, coarse to fine."""
    runs = []
    for f in sorted(out.glob("*_dx*/result.json")):
        r, g = load_run_files(f, f.parent / "gauge.npz")
        r["_series"] = (g["t"], g["eta"], g["theory"])
        runs.append(r)
    order = list(WAVES)
    return sorted(runs, key=lambda r: (-r["dx"], order.index(r["name"])))


def run(dx: float | None = None, out: str | Path = "runs/validate/wave_tank", progress: bool = True,
        end_time: float | None = None, waves=tuple(WAVES)) -> dict:
    """The waves at `dx`, or at each of RESOLUTIONS; end_time shortens the runs (tests). Each run
    keeps its figures in out/<wave>_dx<dx>/; the report and plots cover every run found there, so
    the resolutions may be run one at a time (e.g. --dx 0.05 --wave long on its own)."""
    out = Path(out)
    for wave in waves:
        if wave not in WAVES:
            raise UsageError(f"wave-tank: --wave = {wave!r}: expected one of {', '.join(WAVES)}")
    fresh = []
    for d in [dx] if dx else RESOLUTIONS:
        for wave in waves:
            r = run_wave(wave, d, out, progress, end_time)
            r["passed"] = bool(abs(r["H_error"]) <= H_TOLERANCE and abs(r["T_error"]) <= T_TOLERANCE)
            if end_time is None:
                save_run(r, out / f"{wave}_dx{d:g}")
            fresh.append(r)
    runs = load_runs(out) if end_time is None else fresh  # shortened runs are not kept
    figures = plot(runs, out) if end_time is None else []
    result = {"case": "wave-tank", "waves": [{k: v for k, v in r.items() if k != "_series"} for r in runs],
              "criteria": {"H_error": H_TOLERANCE, "T_error": T_TOLERANCE}, "figures": figures}
    if end_time is None:
        atomic_write_json(out / "result.json", result)
    return result


def describe(result: dict) -> str:
    lines = ["wave tank (seed sec. 4.2): flap paddle, 3.0 m of water, gauge one to two wavelengths out",
             f"{'wave':6} {'dx':>5} {'particles':>9} {'steps':>7} {'wall s':>7} {'gauge x':>7} "
             f"{'H target':>8} {'H':>7} {'H err':>7} {'T target':>8} {'T':>7} {'T err':>7} {'waves':>5}"]
    for r in result["waves"]:
        lines.append(f"{r['name']:6} {r['dx']:5g} {r['particles']:9d} {r['steps']:7d} {r['wall_s']:7.0f} "
                     f"{r['gauge_x']:7g} {r['target_H']:8.3f} {r['measured_H']:7.3f} {100 * r['H_error']:+6.1f}% "
                     f"{r['target_T']:8.3f} {r['measured_T']:7.3f} {100 * r['T_error']:+6.2f}% "
                     f"{r['waves_counted']:5d}  {'pass' if r['passed'] else 'FAIL'}")
    for r in result["waves"]:
        if r.get("reflection_coefficient") is not None:
            lines.append(f"{r['name']} dx {r['dx']:g}: H is the {r['H_method']}; reflection coefficient "
                         f"{r['reflection_coefficient']:.2f}, the gauge's own zero-crossing H "
                         f"{r['gauge_zero_crossing_H']:.3f} m")
    lines.append(f"criteria: |H error| <= {100 * H_TOLERANCE:g} %, |T error| <= {100 * T_TOLERANCE:g} %")
    lines += [f"figure: {f}" for f in result["figures"]]
    return "\n".join(lines)
