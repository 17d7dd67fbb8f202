"""The whole particle set on rank 0, ordered by particle id, for outputs and monitors: a run on
several ranks writes the files a run on one writes."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from sph_core.particles import STATE, Particles

GATHERED_FIELDS = ("conc", "mu_eff")  # the fields that snapshots write


def gather_rows(comm, a: np.ndarray):
    """The rows of every rank's `a`, concatenated in rank order on rank 0 (None elsewhere)."""
    counts = comm.gather(a.shape[0], root=0)
    if comm.rank != 0:
        comm.Gatherv(np.ascontiguousarray(a).view(np.uint8) if a.dtype == np.bool_ else np.ascontiguousarray(a),
                     None, root=0)
        return None
    out = np.empty((sum(counts),) + a.shape[1:], a.dtype)
    row = int(np.prod(a.shape[1:], dtype=np.int64))
    view = out.view(np.uint8) if a.dtype == np.bool_ else out
    send = np.ascontiguousarray(a).view(np.uint8) if a.dtype == np.bool_ else np.ascontiguousarray(a)
    comm.Gatherv(send, [view, np.asarray(counts) * row], root=0)
    return out


class GatheredSolver:
    """What outputs and monitors read of a solver (particles, fields, t, steps, pressure(),
    phase(), ...), with the owned particles of every rank gathered on rank 0 by refresh(), a
    collective call. On other ranks its particles stay None."""

    def __init__(self, solver):
        self.solver = solver
        self.comm = solver.halo.comm
        self.root = self.comm.rank == 0
        for name in ("scene", "dim", "h", "kernel", "groups", "eos", "fx", "v_max", "v_max_source", "tuner"):
            setattr(self, name, getattr(solver, name))
        self.particles = None
        self.fields = None
        self.refresh()

    def refresh(self) -> None:
        self.release()  # the old copy goes before the new one comes
        s, n = self.solver, self.solver.owned()
        self.t, self.steps = s.t, s.steps
        ids = gather_rows(self.comm, s.particles.ids[:n])
        order = np.argsort(ids, kind="stable") if self.root else None

        def gathered(a):  # one array at a time: rank 0 holds the set once, plus one array
            got = gather_rows(self.comm, a[:n] if a.size else a)
            return got[order] if self.root and got.size else got

        state = {name: gathered(getattr(s.particles, name)) for name in STATE}
        fields = {name: gathered(s.fields.arrays[name]) for name in GATHERED_FIELDS}
        if self.root:
            self.particles = Particles(**state)
            self.fields = SimpleNamespace(**fields)

    def release(self) -> None:
        """Drop the gathered copy (rank 0 holds the whole set only while it writes or samples)."""
        self.particles = self.fields = None

    def pressure(self) -> np.ndarray:
        from sph_core.solver import Solver

        return Solver.pressure(self)

    def phase(self) -> np.ndarray:
        from sph_core.solver import Solver

        return Solver.phase(self)
