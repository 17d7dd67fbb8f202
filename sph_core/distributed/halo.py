"""Owned particles and ghosts of one rank, and the exchanges between ranks.

A rank's particle arrays hold its owned particles first, [0, n_own), then its ghosts: copies
of the other ranks' particles within the lists' reach (1 + skin) h of its box. Lists are built for
the owned particles only, so every pair pass computes owned values; after a pass, refresh()
copies what it wrote from the owners to the ghosts. At each list rebuild the ghosts are dropped,
owned particles that left the box go to their new owner (migration), and the ghosts are chosen
anew; between rebuilds (a skin) only their positions, velocities and densities are refreshed."""
from __future__ import annotations

import numpy as np
from mpi4py import MPI
from mpi4py.util.dtlib import from_numpy_dtype

from sph_core.distributed.decompose import Boxes, rcb
from sph_core.neighbours import cell_keys, counting_sort, max_displacement

WALL_WEIGHT = 0.3  # a wall particle's work against a fluid one's (walls list only the fluid)
MOVED = ("pos", "vel", "rho")  # what changes between list rebuilds: refreshed at every step


def exchange(comm, a: np.ndarray, send: np.ndarray, counts: np.ndarray, recv_counts: np.ndarray) -> np.ndarray:
    """The rows a[send] (grouped by destination rank, counts[r] to rank r) sent out; returns the
    rows received, grouped by source rank (recv_counts[r] from rank r)."""
    row = int(np.prod(a.shape[1:], dtype=np.int64))
    out = np.empty((int(recv_counts.sum()),) + a.shape[1:], a.dtype)
    sendbuf = np.ascontiguousarray(a[send])
    if a.dtype == np.bool_:
        sendbuf, out_view = sendbuf.view(np.uint8), out.view(np.uint8)
    else:
        out_view = out
    kind = from_numpy_dtype(sendbuf.dtype)
    sc, rc = counts * row, recv_counts * row
    sd = np.concatenate(([0], np.cumsum(sc)[:-1]))
    rd = np.concatenate(([0], np.cumsum(rc)[:-1]))
    comm.Alltoallv([sendbuf, (sc, sd), kind], [out_view, (rc, rd), kind])
    return out


class Halo:
    """This rank's part of the particle set (see the module docstring)."""

    def __init__(self, comm, solver):
        self.comm, self.rank, self.size = comm, comm.rank, comm.size
        self.reach = solver.neighbours.h_list
        self.n_own = solver.particles.n
        self.send = np.zeros(0, np.int64)  # owned rows sent as ghosts, grouped by destination
        self.counts = np.zeros(self.size, np.int64)
        self.recv_counts = np.zeros(self.size, np.int64)
        self.bytes_sent = 0  # ghost-refresh bytes sent since the last reset
        p = solver.particles
        s = solver.scene
        mine = np.arange(p.n) % self.size == self.rank  # the full set is on every rank: a share each
        self.boxes = rcb(comm, p.pos[mine], self.weights(p)[mine], np.asarray(s.domain[0], float),
                         np.asarray(s.domain[1], float), s.dim, self.reach, s.source)
        self._keep(solver, self.boxes.owner(p.pos) == self.rank)
        self.n_own = solver.particles.n

    @staticmethod
    def weights(p) -> np.ndarray:
        return np.where(p.movable, 1.0, WALL_WEIGHT)

    # --- the per-particle arrays ---------------------------------------------------
    @staticmethod
    def _arrays(solver) -> list:
        """(owner, name) of every per-particle array that travels with a particle."""
        from sph_core.particles import STATE

        p, f, nb = solver.particles, solver.fields, solver.neighbours
        out = [(p, name) for name in STATE]
        out += [(f, name) for name, a in f.arrays.items() if a.shape[0] == p.n and a.size]
        if nb.pair_count.size == p.n:
            out.append((nb, "pair_count"))
        return out

    @staticmethod
    def _get(owner, name):
        return owner.arrays[name] if hasattr(owner, "arrays") and name in owner.arrays else getattr(owner, name)

    @staticmethod
    def _set(owner, name, a):
        if hasattr(owner, "arrays") and name in owner.arrays:
            owner.arrays[name] = a
        else:
            setattr(owner, name, a)

    def _apply(self, solver, fn) -> None:
        for owner, name in self._arrays(solver):
            self._set(owner, name, fn(self._get(owner, name)))
        n = solver.particles.n
        nb = solver.neighbours
        nb.keys = np.zeros(n, np.int32)
        nb.order = np.zeros(n, np.int32)
        nb.scratch.clear()
        solver.fields.resize(n)

    def _keep(self, solver, keep: np.ndarray) -> None:
        self._apply(solver, lambda a: a[keep])

    # --- exchanges -------------------------------------------------------------------
    def refresh(self, solver, names) -> None:
        """Ghost rows of the named arrays (particle state or fields) from their owners."""
        p, f = solver.particles, solver.fields
        for name in names:
            owner = f if name in f.arrays else p
            a = self._get(owner, name)
            if a.shape[0] != p.n or not a.size:
                continue
            a[self.n_own:] = exchange(self.comm, a[: self.n_own], self.send, self.counts, self.recv_counts)
            self.bytes_sent += self.send.size * a[0].nbytes

    def rebuild(self, solver, steps: int) -> None:
        """Drop the ghosts, take out escaped particles, migrate, sort the owned particles (and
        reorder them every REORDER_EVERY steps), choose the ghosts and build the lists."""
        nb = solver.neighbours
        self._keep(solver, np.arange(solver.particles.n) < self.n_own)
        solver._remove_escaped()
        self._migrate(solver)
        p = solver.particles
        self.n_own = p.n
        nb.owned = None
        nb.sort(p, steps, solver.fields)
        self._add_ghosts(solver)
        g = nb.grid
        cell_keys(p.pos, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, nb.keys)
        counting_sort(nb.keys, nb.n_cells, nb.order, nb.cell_start)
        nb.owned = self.n_own
        nb.find_pairs(p)

    def lists_valid(self, solver) -> bool:
        """With a skin: whether no owned particle anywhere has moved half of it since the build."""
        nb, p = solver.neighbours, solver.particles
        if nb.skin <= 0.0 or nb.pos_built.shape[0] != p.n:
            return False
        moved = max_displacement(p.pos[: self.n_own], nb.pos_built[: self.n_own])
        return self.comm.allreduce(moved, op=MPI.MAX) <= 0.5 * nb.skin

    def update(self, solver, steps: int) -> None:
        """After the drift: a rebuild, or (lists still valid) the moved ghost state refreshed."""
        from sph_core.neighbours import any_outside

        p = solver.particles
        lo, hi = solver._domain
        escaped = any_outside(p.pos[: self.n_own], p.movable[: self.n_own], lo, hi)
        if not self.comm.allreduce(bool(escaped), op=MPI.LOR) and self.lists_valid(solver):
            self.refresh(solver, MOVED)
        else:
            self.rebuild(solver, steps)

    def _migrate(self, solver) -> None:
        p = solver.particles
        dest = self.boxes.owner(p.pos)
        dest[dest < 0] = self.rank  # a non-finite position stays: the run's check reports it
        order = np.argsort(dest, kind="stable")
        counts = np.bincount(dest, minlength=self.size).astype(np.int64)
        recv = np.empty(self.size, np.int64)
        self.comm.Alltoall(counts, recv)
        self._apply(solver, lambda a: exchange(self.comm, a, order, counts, recv))

    def _add_ghosts(self, solver) -> None:
        p = solver.particles
        parts, counts = [], np.zeros(self.size, np.int64)
        for r in range(self.size):
            if r != self.rank:
                rows = np.flatnonzero(self.boxes.near(p.pos, r, self.reach))
                parts.append(rows)
                counts[r] = rows.size
        self.send = np.concatenate(parts) if parts else np.zeros(0, np.int64)
        self.counts = counts
        self.recv_counts = np.empty(self.size, np.int64)
        self.comm.Alltoall(counts, self.recv_counts)
        n_own = p.n
        self._apply(solver, lambda a: np.concatenate(
            (a, exchange(self.comm, a, self.send, self.counts, self.recv_counts))))
        solver.neighbours.pair_count[n_own:] = 0

    # --- global quantities -------------------------------------------------------------
    def min(self, x: float) -> float:
        return self.comm.allreduce(x, op=MPI.MIN)

    def max(self, x: float) -> float:
        return self.comm.allreduce(x, op=MPI.MAX)

    def sum(self, x):
        return self.comm.allreduce(x, op=MPI.SUM)
