"""Run under mpiexec by tests/test_distributed.py: each named case stepped on one rank (rank 0
alone) and on all ranks together; prints one JSON line per case from rank 0 with the largest
differences of the two, particle by particle (by id).

    mpiexec -n 2 python tests/mpi_cases.py STEPS CASE [CASE ...]
"""
import json
import sys
from pathlib import Path

import numpy as np

from coupling.validation import couette
from sph_core import cases
from sph_core.distributed import world
from sph_core.distributed import gather
from sph_core.monitors import Monitors
from sph_core.scene import load_scene, scene_from_dict
from sph_core.solver import Solver

ROOT = Path(__file__).resolve().parents[1]
WATER = {"gravity": {}, "viscosity": {}, "xsph": {}}


def harbour(solver):
    solver.set_source_speed("tunnel", 8.8)
    solver.set_group_motion("hull", velocity=np.array([0.5, 0.0]))


def flap(solver):
    solver.set_group_motion("flap", omega=0.3)


def always_rebalance(solver):
    if solver.halo is not None:
        solver.halo.balance_share = -1.0  # new boxes at every balance check, however even the work


CASES = {  # name -> (scene, set-up before stepping)
    "dambreak2d": (lambda: load_scene(ROOT / "scenes/dambreak_2d.toml"), None),
    "skin": (lambda: load_scene(ROOT / "scenes/dambreak_2d.toml", [("scene.skin", 0.2)]), None),
    "louvain": (lambda: scene_from_dict({**cases.louvain_dict(0.02, {e: {} for e in cases.LOUVAIN_EFFECTS})},
                                        "louvain"), None),
    "dambreak3d": (lambda: scene_from_dict(cases.dambreak3d_dict(0.0114, WATER), "dambreak3d"), None),
    "rebalanced": (lambda: load_scene(ROOT / "scenes/dambreak_2d.toml"), always_rebalance),
    "couette": (lambda: scene_from_dict(couette.scene_dict(0.0, 10.0, dx=0.05), "couette"), None),
    "harbour": (lambda: load_scene(ROOT / "scenes/unberthing/harbour_2d.toml", [("scene.dx", 0.8)]), harbour),
    "wavetank": (lambda: load_scene(ROOT / "scenes/wave_tank/tank.toml", [("scene.dx", 0.1)]), flap),
}


def state(solver):
    """The whole set by id (on rank 0; collective on several ranks)."""
    p, n = solver.particles, solver.owned()
    got = gather.in_id_order(solver, {name: (lambda name=name: getattr(p, name)[:n]) for name in ("ids", "pos", "vel", "rho")})
    return {**{name: get() for name, get in got.items()}, "t": solver.t}


def relative(a: float, b: float) -> float:
    """|a - b| / |b|; 0 where both are nan or equal, inf where one alone is nan."""
    if a == b or (np.isnan(a) and np.isnan(b)):
        return 0.0
    return float(abs(a - b) / abs(b)) if np.isfinite(a - b) and b != 0 else float("inf")


def forces(solver):
    return np.asarray(solver.group_forces()[0]) if solver.groups else np.zeros((0, 3))


def run(name: str, steps: int, comm):
    make, setup = CASES[name]
    scene = make()

    def stepped(comm_or_none):
        s = Solver(scene, comm_or_none)
        for g in s.groups:
            s.want_force(g)
        if setup:
            setup(s)
        monitors = Monitors(s)  # collective: bed levels at the start
        for _ in range(steps):
            s.step()
        return s, monitors.values(0.0)

    serial = None
    if comm.rank == 0:
        s, values = stepped(None)
        serial = (state(s), forces(s), values)
    comm.Barrier()
    d, values = stepped(comm)
    f = forces(d)
    got = state(d)
    if comm.rank != 0:
        return
    ref, f_ref, v_ref = serial
    out = {"case": name, "ranks": comm.size, "particles": int(ref["ids"].size), "steps": steps,
           "same_ids": bool(np.array_equal(ref["ids"], got["ids"])), "dt_same": ref["t"] == got["t"],
           "t": ref["t"], "t_ranks": got["t"],
           "ghosts": d.particles.n - d.halo.n_own, "owned": d.halo.n_own, "rebalances": d.halo.rebalances}
    if out["same_ids"]:
        out["pos"] = float(np.abs(ref["pos"] - got["pos"]).max())
        out["vel"] = float(np.abs(ref["vel"] - got["vel"]).max())
        out["rho_rel"] = float((np.abs(ref["rho"] - got["rho"]) / ref["rho"]).max())
    out["monitors"] = len(v_ref)
    out["monitors_rel"] = {k: relative(values[k], v) for k, v in v_ref.items()}
    scale = float(np.abs(f_ref).max()) if f_ref.size else 0.0
    out["force_rel"] = float(np.abs(f - f_ref).max() / scale) if scale > 0 else 0.0
    print(json.dumps(out), flush=True)


def main():
    comm = world()
    if comm is None:
        sys.exit("run under mpiexec with 2 or more ranks")
    gather.CHUNK_ROWS = 997  # the whole set comes to rank 0 in many pieces
    steps = int(sys.argv[1])
    for name in sys.argv[2:]:
        run(name, steps, comm)


if __name__ == "__main__":
    main()
