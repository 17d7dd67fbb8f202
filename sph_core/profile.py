"""Where a step's time goes: wall time of each numba pass the solver calls, and of a bare
pass over the neighbour lists (sum of W over neighbours), the floor any pass over pairs costs."""
from __future__ import annotations

import time
from contextlib import contextmanager

import numpy as np
from numba import njit, prange

import sph_core.neighbours as neighbours_module
import sph_core.solver as solver_module
import sph_core.walls as walls_module
from sph_core.kernel import w
from sph_core.neighbours import n_rows, separation, sphere_row

# the passes the solver calls, by the name its modules call them under, with what they do
PHASES = {
    "cell_keys": "neighbour search: cell keys",
    "counting_sort": "neighbour search: counting sort",
    "gather_rows": "reordering particles by cell",
    "fill_pairs": "neighbour lists (cell sweep)",
    "pair_offsets": "neighbour lists: offsets",
    "no_slip_pass": "wall no-slip velocities (pairs)",
    "correction_pass": "kernel gradient correction (pairs)",
    "stress_gradient_pass": "wall stress gradient (pairs)",
    "shift_pass": "particle shifting (pairs)",
    "rates_pass": "continuity, XSPH, strain rate (pairs)",
    "wall_strain_pass": "wall strain rate (pairs)",
    "stress_pass": "pressure and stress (per particle)",
    "wall_pressure_pass": "generalised wall pressure (pairs)",
    "momentum_pass": "momentum, eq. 3 (pairs)",
    "stable_dt": "time step, eq. 17",
    "kick": "kick (integration)",
    "drift": "drift (integration)",
    "place_walls": "placing moving walls",
    "any_outside": "domain check",
}


@njit(cache=True, parallel=True)
def kernel_sum_pass(pos, pair_start, pair_count, pairs, spread, three_d, h, sigma, out):
    """out_i = sum_j W_ij over the neighbour lists: the reads of every physics pass with the
    least work per pair (three_d as in interactions.rates_pass)."""
    for k in prange(spread.size):
        i = spread[k]
        s = 0.0
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        for slot in range(pair_start[i], pair_start[i] + pair_count[i]):
            j = pairs[slot]
            r2 = separation(xi, yi, zi, pos, j, three_d)[3]
            s += w(np.sqrt(r2), h, sigma)
        out[i] = s


@njit(cache=True)
def candidate_count(pos, keys, cell_start, origin, cell, split, nx, ny, nz, h):
    """Pairs the cell sweep tests (particles in the clipped rows of cells, summed), for lists
    built at the current positions."""
    total = 0
    for i in range(keys.size):
        for k in range(n_rows(nz)):
            lo, hi = sphere_row(pos[i], keys[i], k, origin, cell, split, nx, ny, nz, h * h, cell_start)
            total += hi - lo
    return total


@contextmanager
def timed_passes(totals: dict):
    """Within the block, every pass in PHASES that solver.py calls adds its wall time to
    totals[name] (seconds) and its call count to totals[name + '#']."""
    modules = (solver_module, neighbours_module, walls_module)
    originals = {(m, name): getattr(m, name) for m in modules for name in PHASES if hasattr(m, name)}

    def wrap(name, fn):
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            totals[name] = totals.get(name, 0.0) + time.perf_counter() - t0
            totals[name + "#"] = totals.get(name + "#", 0) + 1
            return out
        return timed

    try:
        for (m, name), fn in originals.items():
            setattr(m, name, wrap(name, fn))
        yield totals
    finally:
        for (m, name), fn in originals.items():
            setattr(m, name, fn)


def profile_steps(solver, steps: int) -> dict:
    """Time `steps` steps of a warmed-up solver pass by pass; the rest of the step (Python
    glue, array swaps) is `other`. Also times the bare kernel-sum pass as often as steps."""
    totals: dict = {}
    t0 = time.perf_counter()
    with timed_passes(totals):
        for _ in range(steps):
            solver.step()
    wall = time.perf_counter() - t0
    p, nb = solver.particles, solver.neighbours
    g = nb.grid
    out = np.empty(p.n)
    args = (p.pos, *solver.pair_lists(), solver.kernel.three_d, solver.h, solver.kernel.sigma, out)
    kernel_sum_pass(*args)
    t1 = time.perf_counter()
    for _ in range(steps):
        kernel_sum_pass(*args)
    floor = (time.perf_counter() - t1) / steps
    candidates = float(candidate_count(p.pos, nb.keys, nb.cell_start, g.origin, g.cell, g.split, g.nx, g.ny, g.nz,
                                       nb.h_list) / p.n)
    rows = [{"pass": name, "what": PHASES[name], "calls_per_step": totals[name + "#"] / steps,
             "ms_per_step": 1e3 * totals[name] / steps, "share": totals[name] / wall}
            for name in PHASES if name in totals]
    rows.sort(key=lambda r: -r["ms_per_step"])
    other = wall - sum(totals[name] for name in PHASES if name in totals)
    rows.append({"pass": "other", "what": "Python glue between passes", "calls_per_step": 1.0,
                 "ms_per_step": 1e3 * other / steps, "share": other / wall})
    step_ms = 1e3 * wall / steps
    return {"particles": p.n, "steps": steps, "step_ms": step_ms, "passes": rows,
            "kernel_sum_ms": 1e3 * floor, "kernel_sum_passes_per_step": step_ms / (1e3 * floor),
            "neighbours_mean": float(solver.neighbours.pair_count[p.movable].mean()) + 1.0,
            "list_entries_mean": float(solver.neighbours.pair_count.mean()), "candidates_mean": candidates}


def describe_profile(r: dict) -> str:
    beside = ", beside one busy process" if r.get("contended") else ""
    lines = [f"{r['particles']} particles, {r['steps']} steps{beside}: {r['step_ms']:.2f} ms a step",
             f"{'pass':>20} {'calls':>6} {'ms/step':>8} {'share':>6}  what"]
    for row in r["passes"]:
        lines.append(f"{row['pass']:>20} {row['calls_per_step']:6.1f} {row['ms_per_step']:8.3f} "
                     f"{100 * row['share']:5.1f}%  {row['what']}")
    lines.append(f"bare pass over the neighbour lists (sum of W): {r['kernel_sum_ms']:.3f} ms; a step costs "
                 f"{r['kernel_sum_passes_per_step']:.1f} such passes")
    lines.append(f"neighbours within h: {r['neighbours_mean']:.1f} a fluid particle (itself included); "
                 f"list entries {r['list_entries_mean']:.1f} a particle (walls list only the fluid); "
                 f"{r['candidates_mean']:.1f} candidates tested a particle")
    return "\n".join(lines)
