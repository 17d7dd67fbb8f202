"""`kolk bench --suite`: the benchmark suite of the speed issue, each point in its own process
(so its peak memory and compile time are its own, and numba's thread count is set at start).

Rows: the 2D dam break at about 20k particles on 2 and 1 threads (steps over 0.02 s of
simulated time after warm-up, medians of `repeats` runs), the same beside one busy process
(`contended`: 2 threads tuned, 1 thread, 2 threads fixed; at about 20k and 2k particles),
a 3D dam break at about 100k, the
water/soil Louvain step at about 20k, size sweeps 10k -> 1M particles in 2D and 3D, and the
start-up of `kolk run` with cached and with freshly compiled kernels. Sweep points count a fixed
number of particle-steps (about SWEEP_WORK) rather than a fixed simulated time, which at 1M
particles would take a hundred times as many steps as at 10k."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SWEEP_2D = (10_000, 30_000, 100_000, 300_000, 1_000_000)
SWEEP_3D = (10_000, 30_000, 100_000, 300_000, 1_000_000)
QUICK_SWEEP = (10_000, 30_000, 100_000)
SWEEP_WORK = 3e7  # particle-steps timed per sweep point
CONTENDED = {20_000: 300, 2_000: 1500}  # particles: steps timed beside the busy process
KEYS = ("particles", "steps", "wall_s", "compile_s", "particle_steps_per_s", "threads", "peak_rss_bytes",
        "fluid_particles", "entries_per_particle", "entry_steps_per_s")
START_SCENE = Path(__file__).resolve().parents[1] / "scenes" / "dambreak_2d.toml"


def run_point(threads: int | None = None, env: dict | None = None, **kwargs) -> dict:
    """One bench.bench(**kwargs) in a fresh Python process with `threads` numba threads."""
    env = dict(os.environ if env is None else env)
    if threads is not None:
        env["NUMBA_NUM_THREADS"] = str(threads)
    done = subprocess.run([sys.executable, "-m", "sph_core.bench", json.dumps(kwargs)], env=env,
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"bench point {kwargs} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _median_run(repeats: int, **kwargs) -> dict:
    runs = sorted((run_point(**kwargs) for _ in range(repeats)), key=lambda r: r["particle_steps_per_s"])
    best = dict(runs[len(runs) // 2])
    best["runs_particle_steps_per_s"] = [r["particle_steps_per_s"] for r in runs]
    return best


def contended() -> list[dict]:
    """The 2D dam break beside one busy process (bench.competing_load): on 2 threads with the
    thread tuner, on 1 thread, and on 2 threads fixed (KOLK_TUNE_THREADS=0)."""
    from sph_core.threads import TUNE_ENV

    rows = []
    for n, steps in CONTENDED.items():
        for threads, tuned in ((2, True), (1, True), (2, False)):
            env = dict(os.environ, **({} if tuned else {TUNE_ENV: "0"}))
            r = run_point(threads=threads, env=env, case="dambreak", particles=n, steps=steps, contended=True)
            rows.append(r)
    return rows


def sweep(case: str, sizes, threads: int | None = None) -> dict:
    """Points of `case` at each size, the spread of the cost per particle-step, and the largest
    point's cost against the smallest's per particle-step, fluid particle-step and list entry
    and step. A finer scene has a smaller share of wall particles, whose lists hold only the
    fluid (in 3D about 2 entries a wall particle against 55 a fluid one): each of its particles
    costs more."""
    points = []
    for n in sizes:
        steps = int(min(2000, max(10, SWEEP_WORK / n)))
        points.append(run_point(threads=threads, case=case, particles=n, steps=steps, warmup_steps=2))
    cost = [1.0 / p["particle_steps_per_s"] for p in points]
    unit = {"particle": cost, "fluid": [c * p["particles"] / p["fluid_particles"] for c, p in zip(cost, points)],
            "entry": [1.0 / p["entry_steps_per_s"] for p in points]}
    biggest = points[-1]
    return {"case": case, "points": points, "cost_ratio": max(cost) / min(cost),
            "growth": {what: c[-1] / c[0] for what, c in unit.items()},  # the largest point's cost / the smallest's
            "bytes_per_particle": biggest["peak_rss_bytes"] / biggest["particles"],
            "array_bytes_per_particle": (biggest["peak_rss_bytes"] - biggest["baseline_rss_bytes"])
            / biggest["particles"]}


def start_up(scene: Path = START_SCENE) -> dict:
    """Seconds from launching `kolk run SCENE --steps 1` to its exit: once with the kernels in
    numba's cache, once with an empty cache (a cold compile)."""
    def timed(env) -> float:
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "coupling.cli", "run", str(scene), "--steps", "1",
                            "--quiet", "--out", out], env=env, check=True, capture_output=True)
            return time.perf_counter() - t0

    timed(dict(os.environ))  # fill the cache
    cached = timed(dict(os.environ))
    with tempfile.TemporaryDirectory() as cache:
        cold = timed(dict(os.environ, NUMBA_CACHE_DIR=cache))
    return {"scene": str(scene), "cached_s": cached, "cold_s": cold}


def suite(quick: bool = False, repeats: int = 3) -> dict:
    """The whole suite (quick: one run per headline row, sweeps to 100k only)."""
    repeats = 1 if quick else repeats
    sizes2, sizes3 = (QUICK_SWEEP, QUICK_SWEEP) if quick else (SWEEP_2D, SWEEP_3D)
    headline = _median_run(repeats, threads=2, case="dambreak", particles=20_000)
    three_d = run_point(threads=2, case="dambreak3d", particles=100_000, steps=50)
    return {
        "headline": headline,
        "one_thread": _median_run(repeats, threads=1, case="dambreak", particles=20_000),
        "contended": contended(),
        "dambreak3d": three_d,
        "ratio_3d_2d": three_d["particle_steps_per_s"] / headline["particle_steps_per_s"],
        "ratio_3d_2d_per_entry": three_d["entry_steps_per_s"] / headline["entry_steps_per_s"],
        "louvain": run_point(threads=2, case="louvain", particles=20_000, steps=200),
        "sweep_2d": sweep("dambreak", sizes2, threads=2),
        "sweep_3d": sweep("dambreak3d", sizes3, threads=2),
        "start_up": start_up(),
        "particles": headline["particles"], "steps": headline["steps"], "wall_s": headline["wall_s"],
        "compile_s": headline["compile_s"], "particle_steps_per_s": headline["particle_steps_per_s"],
        "threads": headline["threads"], "peak_rss_bytes": headline["peak_rss_bytes"],
    }


def _row(name: str, r: dict) -> str:
    return (f"| {name} | {r['particles']:,} | {r['threads']} | {r['steps']} | {r['wall_s']:.2f} | "
            f"{r['particle_steps_per_s'] / 1e6:.2f} | {r['entries_per_particle']:.1f} | "
            f"{r['compile_s']:.1f} | {r['peak_rss_bytes'] / 1e6:.0f} |")


def describe_suite(r: dict) -> str:
    lines = ["| case | particles | threads | steps | wall [s] | M particle-steps/s | list entries a particle | "
             "build+compile [s] | peak RSS [MB] |", "|---|---|---|---|---|---|---|---|---|"]
    lines.append(_row("2D dam break (headline)", r["headline"]))
    lines.append(_row("2D dam break", r["one_thread"]))
    for c in r.get("contended", []):
        how = "tuned" if c["tuned"] else ("fixed" if c["threads"] > 1 else "")
        lines.append(_row(f"2D dam break beside a busy process{', ' + how if how else ''}", c))
    lines.append(_row("3D dam break", r["dambreak3d"]))
    lines.append(_row("2D Louvain, water and soil", r["louvain"]))
    for key, what in (("sweep_2d", "2D sweep"), ("sweep_3d", "3D sweep")):
        for p in r[key]["points"]:
            lines.append(_row(what, p))
    runs = ", ".join(f"{x / 1e6:.2f}" for x in r["headline"].get("runs_particle_steps_per_s", []))
    lines.append("")
    lines.append(f"headline runs: {runs} M particle-steps/s (median {r['particle_steps_per_s'] / 1e6:.2f})")
    lines.append(f"3D dam break against the headline: {r['ratio_3d_2d']:.2f} of its particle-steps/s, "
                 f"{r['ratio_3d_2d_per_entry']:.2f} of its list entries x steps per second")
    for key, what in (("sweep_2d", "2D"), ("sweep_3d", "3D")):
        s = r[key]
        g = s["growth"]
        lines.append(f"{what} sweep: cost per particle-step varies {s['cost_ratio']:.2f}x; the largest point's cost "
                     f"against the smallest's: {g['particle']:.2f} per particle-step, {g['fluid']:.2f} per fluid "
                     f"particle-step, {g['entry']:.2f} per list entry and step; at "
                     f"{s['points'][-1]['particles']:,} particles peak memory {s['bytes_per_particle']:.0f} "
                     f"bytes a particle ({s['array_bytes_per_particle']:.0f} above the interpreter's own)")
    su = r["start_up"]
    lines.append(f"kolk run --steps 1 of {Path(su['scene']).name}: {su['cached_s']:.1f} s with cached kernels, "
                 f"{su['cold_s']:.1f} s compiling them")
    return "\n".join(lines)
