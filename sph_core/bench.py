"""`kolk bench`: particle-steps per second of a 2D dam break (seed sec. 3.1 geometry), a 3D
dam break, the Louvain erosional dam break (sec. 3.4, water on a soil bed, all soil effects)
or the wave tank at rest (sec. 4.2, scenes/wave_tank/tank.toml with its effects: density
diffusion, gradient correction, damping zone), refined to the requested particle count, with
any effect switched off; `shares` times each effect. Run as
`python -m sph_core.bench '{json kwargs}'` it prints one bench() as JSON (the suite runs each
point in its own process, so memory and compile time are the point's own)."""
from __future__ import annotations

import functools
import math
import subprocess
import sys
import time
from contextlib import contextmanager, nullcontext
from dataclasses import replace
from pathlib import Path

import numba

from sph_core.cases import (A, LOUVAIN_BED, LOUVAIN_EFFECTS, LOUVAIN_WATER, dambreak3d_dict, dambreak_dict,
                            louvain_dict)
from sph_core.particles import block_positions
from sph_core.runlog import peak_rss_bytes
from sph_core.effects import NEEDS
from sph_core.scene import WALL_LAYERS, Scene, load_scene, scene_from_dict
from sph_core.solver import Solver

CASES = ("dambreak", "dambreak3d", "louvain", "wavetank")
WATER = ("gravity", "viscosity", "xsph")
WAVE_TANK = Path(__file__).resolve().parents[1] / "scenes" / "wave_tank" / "tank.toml"
NAMES = {"dambreak": "2D dam break", "dambreak3d": "3D dam break", "louvain": "2D Louvain erosional dam break",
         "wavetank": "2D wave tank at rest"}


@functools.cache
def wave_tank() -> Scene:
    """scenes/wave_tank/tank.toml, read once."""
    return load_scene(WAVE_TANK)


def case_effects(case: str) -> tuple:
    """The effects a case runs with when none is switched off."""
    if case == "wavetank":
        return tuple(wave_tank().effects)
    return LOUVAIN_EFFECTS if case == "louvain" else WATER


def _extent(case: str) -> tuple[int, float, float]:
    """(dimension, fluid volume [m^dim], wall area [m^(dim-1)]) of a case."""
    if case == "dambreak":
        return 2, 2 * A * A, 21 * A
    if case == "dambreak3d":  # floor 6a x 2a, sides 2 x 6a x 2.5a, ends 2 x 2a x 2.5a
        return 3, 8 * A ** 3, 52 * A * A
    (lw, hw), (ls, hs) = LOUVAIN_WATER, LOUVAIN_BED
    return 2, lw * hw + ls * hs, ls + 2 * 2.5 * (hs + hw)


def _spacing(case: str, particles: int) -> float:
    """dx giving about `particles` particles: fluid volume / dx^dim plus walls WALL_LAYERS
    thick, solved by bisection (the count falls monotonically with dx). The wave tank's walls
    are blocks of their own thickness: its count at the scene's dx scales as 1 / dx^2."""
    if case == "wavetank":
        scene = wave_tank()
        return scene.dx * math.sqrt(sum(len(block_positions(scene, b)) for b in scene.blocks) / particles)
    dim, volume, area = _extent(case)
    lo, hi = 1e-7, 1.0
    for _ in range(100):
        dx = math.sqrt(lo * hi)
        count = volume / dx ** dim + WALL_LAYERS * area / dx ** (dim - 1)
        lo, hi = (dx, hi) if count > particles else (lo, dx)
    return math.sqrt(lo * hi)


def effects_without(case: str, off: str) -> list[str]:
    """The case's effects less those named in `off` (comma-separated) and those that need them."""
    effects = list(case_effects(case))
    for name in filter(None, (x.strip() for x in off.split(","))):
        if name not in effects:
            raise ValueError(f"--off: unknown effect {name!r} for {case} (known: {', '.join(effects)})")
        effects.remove(name)
    return [e for e in effects if all(n in effects for n in NEEDS.get(e, ()))]


def _solver(case: str, dx: float, effects: list[str], skin: float = 0.0, comm=None) -> Solver:
    if case == "wavetank":  # the flap, driven from outside in the validation, stays at rest
        scene = wave_tank().with_overrides(dx=dx)
        return Solver(replace(scene, effects={k: v for k, v in scene.effects.items() if k in effects}, skin=skin),
                      comm)
    if case == "louvain":
        d = louvain_dict(dx, effects)
    else:
        d = (dambreak_dict if case == "dambreak" else dambreak3d_dict)(dx, {e: {} for e in effects})
    d["scene"]["skin"] = skin
    return Solver(scene_from_dict(d), comm)


def warmed_solver(case: str, particles: int, off: str = "", threads: int | None = None,
                  warmup_steps: int = 5, skin: float = 0.0, comm=None) -> Solver:
    """A solver of `case` at about `particles` particles (over comm's MPI ranks), its kernels
    compiled by warm-up steps."""
    if case not in CASES:
        raise ValueError(f"unknown bench case {case!r} (known: {', '.join(CASES)})")
    if threads is not None:
        numba.set_num_threads(threads)
    solver = _solver(case, _spacing(case, particles), effects_without(case, off), skin, comm)
    for _ in range(warmup_steps):
        solver.step()
    return solver


@contextmanager
def competing_load():
    """One busy single-threaded process (a Python loop) for the block's duration: the bounded
    competition of `kolk bench --contended`, as a second program on a shared machine."""
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.2)  # running before the timing starts
        yield busy
    finally:
        busy.kill()
        busy.wait()


def bench(particles: int = 20000, off: str = "", threads: int | None = None, sim_time: float | None = None,
          warmup_steps: int = 5, case: str = "dambreak", steps: int | None = None, skin: float = 0.0,
          contended: bool = False) -> dict:
    """Step for sim_time (default 0.02 s for the 2D dam break) or a fixed number of steps (the
    default for the Louvain case, whose viscous time step is about 1e-5 s, the wave tank and
    the 3D dam break); contended: beside one busy process (competing_load) while stepping.
    baseline_rss_bytes: the process's peak memory before the solver is built."""
    if sim_time is None and steps is None:
        sim_time, steps = (0.02, None) if case == "dambreak" else (None, 50 if case == "dambreak3d" else 200)
    from sph_core.distributed import world
    from sph_core.distributed.ranks import Ranks

    baseline = peak_rss_bytes()
    t0 = time.perf_counter()
    comm = world()  # under mpiexec: the case split over the ranks
    solver = warmed_solver(case, particles, off, threads, warmup_steps, skin, comm)
    compile_s = time.perf_counter() - t0
    steps0, t_sim0 = solver.steps, solver.t
    ranks = Ranks(solver)
    if comm is not None:
        solver.halo.reset_counters()
        comm.Barrier()
    entries0 = list_entries(solver, ranks)
    with competing_load() if contended else nullcontext():
        t1 = time.perf_counter()
        if steps is not None:
            for _ in range(steps):
                solver.step()
        else:
            solver.advance_to(t_sim0 + sim_time)
        wall = ranks.max(time.perf_counter() - t1)
    n = ranks.sum(solver.owned())
    taken = solver.steps - steps0
    entries = 0.5 * (entries0 + list_entries(solver, ranks))
    return {**ranks.summary(steps=taken), "case": case, "dx": solver.scene.dx, "skin": skin, "particles": n, "effects": sorted(solver.scene.effects),
            "steps": taken, "sim_time": solver.t - t_sim0, "wall_s": wall, "compile_s": compile_s,
            "step_ms": 1e3 * wall / taken, "particle_steps_per_s": n * taken / wall,
            "fluid_particles": ranks.sum(int(solver.particles.movable[:solver.owned()].sum())),
            "entries_per_particle": entries / n, "entry_steps_per_s": entries * taken / wall,
            "threads": numba.get_num_threads(), "threading_layer": numba.threading_layer(), "contended": contended,
            "tuned": solver.tuner is not None and len(solver.tuner.ladder) > 1,
            "steps_by_threads": dict(solver.tuner.steps_at) if solver.tuner else {numba.get_num_threads(): solver.steps},
            "peak_rss_bytes": ranks.max(peak_rss_bytes()), "baseline_rss_bytes": baseline}


def list_entries(solver, ranks) -> int:
    """Neighbour-list entries of the owned particles, over the ranks: the pair terms a gather
    pass evaluates. Their number per particle grows with the scene (walls and surfaces are a
    smaller share of a finer one), so the sweeps compare costs per entry as well."""
    return int(ranks.sum(int(solver.neighbours.pair_count[:solver.owned()].sum())))


def shares(particles: int = 20000, threads: int | None = None, case: str = "louvain", steps: int = 200,
           repeats: int = 3, skin: float = 0.0, contended: bool = False) -> dict:
    """Wall time per step with all effects, and the share of it each effect costs: 1 - t(without
    it) / t(all), medians of `repeats` runs of `steps` steps each. Switching an effect off also
    switches off those that need it (suspension needs soil); its share includes theirs."""
    def median_step_ms(off: str) -> tuple[float, dict]:
        runs = [bench(particles, off, threads, case=case, steps=steps, skin=skin, contended=contended)
                for _ in range(repeats)]
        return sorted(r["step_ms"] for r in runs)[repeats // 2], runs[0]

    full_ms, base = median_step_ms("")
    effects = base["effects"]
    rows = []
    for name in effects:
        ms, run = median_step_ms(name)
        rows.append({"effect": name, "also_off": sorted(set(effects) - set(run["effects"]) - {name}),
                     "step_ms_without": ms, "share": 1.0 - ms / full_ms})
    return {"case": case, "particles": base["particles"], "threads": base["threads"], "steps": steps,
            "repeats": repeats, "contended": contended, "step_ms": full_ms, "effects": effects, "shares": rows}


def describe(r: dict) -> str:
    what = NAMES[r["case"]]
    if "shares" in r:
        lines = [f"{what}, {r['particles']} particles, {r['threads']} thread(s): {r['step_ms']:.2f} ms a step "
                 f"with {', '.join(r['effects'])} (median of {r['repeats']} x {r['steps']} steps)"]
        for s in r["shares"]:
            also = f" (and {', '.join(s['also_off'])}, which need it)" if s["also_off"] else ""
            lines.append(f"  {s['effect']:>11}: {100 * s['share']:5.1f} % of the step{also}")
        return "\n".join(lines)
    beside = ", beside one busy process" if r.get("contended") else ""
    if r.get("tuned"):
        by = {int(k): v for k, v in r["steps_by_threads"].items()}
        fewer = sum(v for k, v in by.items() if k < r["threads"])
        beside += f" (tuned: {fewer} of {sum(by.values())} steps, warm-up included, on fewer)"
    on = f"{r['ranks']} MPI ranks x {r['threads']} thread(s)" if "ranks" in r else f"{r['threads']} thread(s)"
    ranks = ""
    if "ranks" in r:
        ms = lambda key: "/".join(f"{x:.2f}" for x in r[key])  # noqa: E731
        ranks = (f"; a step: halo exchanges {ms('exchange_ms_per_step')} ms, global reductions "
                 f"{ms('reduce_wait_ms_per_step')} ms, {sum(r['halo_bytes_per_step']) / 1e3:.0f} kB sent "
                 f"(rank by rank; ghosts {'/'.join(map(str, r['ghosts_by_rank']))})")
    return (f"{what}, {r['particles']} particles, effects {', '.join(r['effects']) or 'none'}: "
            f"{r['steps']} steps in {r['wall_s']:.2f} s on {on}{beside} = "
            f"{r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s "
            f"(build + compile + warm-up {r['compile_s']:.1f} s){ranks}")


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(bench(**json.loads(sys.argv[1]))))
