"""Owned particles and ghosts of one rank, and the exchanges between ranks.

A rank's particle arrays hold its owned particles first, [0, n_own), then its ghosts: copies
of the other ranks' particles within the lists' reach (1 + skin) h of its box. Lists are built for
the owned particles only, so every pair pass computes owned values; after a pass, refresh()
copies what it wrote from the owners to the ghosts. At each list rebuild the ghosts are dropped,
owned particles that left the box go to their new owner (migration), and the ghosts are chosen
anew; between rebuilds (a skin) only their positions, velocities and densities are refreshed."""
from __future__ import annotations

import time

import numpy as np
from mpi4py.util.dtlib import from_numpy_dtype

from sph_core.distributed.decompose import rcb
from sph_core.distributed.ranks import World
from sph_core.neighbours import any_outside, cell_keys, counting_sort, max_displacement
from sph_core.particles import STATE as PARTICLE_STATE
from sph_core.physics.declare import CARRIED, KEPT

WALL_WEIGHT = 0.3  # a wall particle's work against a fluid one's at the start (walls list only the fluid)
BALANCE_EVERY = 20  # steps between checks of the ranks' balance
BALANCE_SHARE = 0.1  # the boxes are cut anew when the slowest rank's work is this share above the mean
GROWTH = 1.1  # spare rows of a rank's arrays, for ghosts and arrivals without copying
MOVED = ("pos", "vel", "rho")  # what changes between list rebuilds: refreshed at every step
# a ghost's arrays that no pass reads before the step computes or refreshes them (acceleration,
# drho/dt, XSPH, pressure and stresses, shift, gradient correction and wall stress gradient),
# and the one only its owner's lists use: zeros at a rebuild, not sent
NOT_SENT = ("acc", "drho", "xsph_dv", "p", "p_rho2", "tau_rho2", "shift_dv", "corr", "stress_grad", "needs_acc")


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


class Halo(World):
    """This rank's part of the particle set (see the module docstring); its reductions (World's)
    count the seconds spent waiting in them."""

    def __init__(self, comm, particles, scene, reach: float):
        """Boxes for the scene's particles (built in full on every rank), and only this rank's
        kept: before the solver allocates its fields and lists, which are then for its share."""
        super().__init__(comm)
        self.rank, self.size = comm.rank, comm.size
        self.reach = reach
        self.send = np.zeros(0, np.int64)  # owned rows sent as ghosts, grouped by destination
        self.counts = np.zeros(self.size, np.int64)
        self.recv_counts = np.zeros(self.size, np.int64)
        self.balance_share = BALANCE_SHARE
        self.reset_counters()
        p, s = particles, scene
        mine = np.arange(p.n) % self.size == self.rank  # the full set is on every rank: a share each
        self.boxes = rcb(comm, p.pos[mine], self.weights(p)[mine], np.asarray(s.domain[0], float),
                         np.asarray(s.domain[1], float), s.dim, self.reach, s.source)
        keep = self.boxes.owner(p.pos) == self.rank
        for name in PARTICLE_STATE:
            setattr(p, name, getattr(p, name)[keep])
        self.n_own = p.n

    @staticmethod
    def weights(p) -> np.ndarray:
        return np.where(p.movable, 1.0, WALL_WEIGHT)

    # --- the per-particle arrays ---------------------------------------------------
    @staticmethod
    def _arrays(solver) -> list:
        """(owner, name) of every per-particle array that travels with a particle."""
        p, f, nb = solver.particles, solver.fields, solver.neighbours
        out = [(p, name) for name in PARTICLE_STATE]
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
        self._resized(solver)

    @staticmethod
    def _resized(solver) -> None:
        """The sort's own arrays to the particle count (their contents are made anew)."""
        n = solver.particles.n
        nb = solver.neighbours
        if nb.keys.size != n:
            nb.keys, nb.order = np.empty(n, np.int32), np.empty(n, np.int32)
        nb.scratch.clear()
        solver.fields.resize(n)

    # --- exchanges -------------------------------------------------------------------
    @property
    def ghosts(self) -> int:
        return int(self.recv_counts.sum())

    def _exchange(self, a, send, counts, recv_counts, kind="refresh"):
        """exchange(), timed, its bytes counted under kind ("refresh": ghost fields within a
        step; "rebuild": migration and new ghosts)."""
        t0 = time.perf_counter()
        out = exchange(self.comm, a, send, counts, recv_counts)
        self.exchange_s += time.perf_counter() - t0
        self.bytes_sent[kind] += int(send.size) * (a[0].nbytes if a.shape[0] else 0)
        return out

    def refresh(self, solver, names) -> None:
        """Ghost rows of the named arrays (particle state or fields) from their owners."""
        p, f = solver.particles, solver.fields
        for name in names:
            owner = f if name in f.arrays else p
            a = self._get(owner, name)
            if a.shape[0] != p.n or not a.size:
                continue
            a[self.n_own:] = self._exchange(a[: self.n_own], self.send, self.counts, self.recv_counts)

    def rebuild(self, solver, steps: int, may_reorder: bool = True) -> None:
        """Drop the ghosts, take out escaped particles, migrate, sort the owned particles (and
        reorder them every REORDER_EVERY steps unless may_reorder is False), choose the ghosts
        and build the lists."""
        nb = solver.neighbours
        self.rebuilds += 1
        n_own = self.n_own
        self._apply(solver, lambda a: a[:n_own])  # views: the ghosts' rows go with the next copy
        solver._remove_escaped()
        self._migrate(solver)
        p = solver.particles
        self.n_own = p.n
        nb.owned = None
        if may_reorder and nb.reorder_due(steps):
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
        return self.max(moved) <= 0.5 * nb.skin

    def update(self, solver, steps: int) -> None:
        """After the drift: a rebuild, or (lists still valid) the moved ghost state refreshed."""
        p = solver.particles
        self._count_work()
        lo, hi = solver._domain
        escaped = any_outside(p.pos[: self.n_own], p.movable[: self.n_own], lo, hi)
        if not self.any(escaped) and self.lists_valid(solver):
            self.refresh(solver, MOVED)
            return
        if self._since_check >= BALANCE_EVERY:
            self._balance(solver)
        self.rebuild(solver, steps)

    def _count_work(self) -> None:
        """Add the seconds since the last update, less those spent exchanging and waiting, to
        work_s: what this rank's own particles cost."""
        now, spent = time.perf_counter(), self.exchange_s + self.wait_s
        if self._last_update is not None:
            self.work_s += (now - self._last_update[0]) - (spent - self._last_update[1])
            self._since_check += 1
        self._last_update = (now, spent)

    def _balance(self, solver) -> None:
        """Every BALANCE_EVERY steps (at a list rebuild): if the slowest rank worked more than
        balance_share above the mean, new boxes (cut_by_lists; the next migration moves them)."""
        work = self.comm.allgather(self.work_s)
        self.work_s, self._since_check = 0.0, 0
        mean = sum(work) / len(work)
        if max(work) > (1.0 + self.balance_share) * mean:
            self.cut_by_lists(solver)
            self.rebalances += 1
        self._last_update = (time.perf_counter(), self.exchange_s + self.wait_s)

    def cut_by_lists(self, solver) -> None:
        """New boxes by recursive bisection of the owned particles weighted by their list
        entries plus one: the pair passes' work, the per-particle passes'."""
        n, p, s = self.n_own, solver.particles, solver.scene
        weight = solver.neighbours.pair_count[:n] + 1.0
        self.boxes = rcb(self.comm, p.pos[:n], weight, np.asarray(s.domain[0], float),
                         np.asarray(s.domain[1], float), s.dim, self.reach, s.source)

    def start(self, solver) -> None:
        """The first lists, on boxes cut by a guess of each particle's work (WALL_WEIGHT), then
        the boxes cut anew by the lists' counts and the lists built again."""
        self.rebuild(solver, solver.steps)
        self.cut_by_lists(solver)
        self.rebuild(solver, solver.steps, may_reorder=False)

    def _migrate(self, solver) -> None:
        """Owned particles outside this rank's box to the ranks whose boxes hold them: the
        leavers' rows are filled from the end of the owned ones, arrivals written after them."""
        p = solver.particles
        dest = self.boxes.owner(p.pos, self.rank)
        dest[dest < 0] = self.rank  # a non-finite position stays: the run's check reports it
        leave = np.flatnonzero(dest != self.rank)
        counts = np.bincount(dest[leave], minlength=self.size).astype(np.int64)
        recv = np.empty(self.size, np.int64)
        self.comm.Alltoall(counts, recv)
        self.migrated += int(recv.sum())
        if not (leave.size or recv.sum()):
            return
        send = leave[np.argsort(dest[leave], kind="stable")]
        keep = p.n - leave.size
        holes = leave[leave < keep]
        fillers = np.setdiff1d(np.arange(keep, p.n), leave, assume_unique=True)
        for owner, name in self._arrays(solver):
            a = self._get(owner, name)
            arrivals = self._exchange(a, send, counts, recv, "rebuild")
            a[holes] = a[fillers]
            self._append(owner, name, a, keep, arrivals)
        self._resized(solver)

    def _append(self, owner, name, a, keep: int, rows) -> None:
        """Set owner's array `name` to a[:keep] followed by rows: in place where a's buffer has
        the room (arrays keep GROWTH spare rows), else in a new buffer."""
        n = keep + rows.shape[0]
        base = a.base
        if not (isinstance(base, np.ndarray) and base.shape[0] >= n and base.shape[1:] == a.shape[1:]
                and base.dtype == a.dtype and base.ctypes.data == a.ctypes.data):
            base = np.empty((int(GROWTH * n) + 16,) + a.shape[1:], a.dtype)
            base[:keep] = a[:keep]
        base[keep:n] = rows
        self._set(owner, name, base[:n])

    def _add_ghosts(self, solver) -> None:
        """Copies of the other ranks' particles within reach of this rank's box after its own."""
        p = solver.particles
        self.send, self.counts = self.boxes.halo(p.pos, self.rank, self.reach)
        self.recv_counts = np.empty(self.size, np.int64)
        self.comm.Alltoall(self.counts, self.recv_counts)
        n_own, n_ghosts = p.n, int(self.recv_counts.sum())
        for owner, name in self._arrays(solver):
            a = self._get(owner, name)
            if name in NOT_SENT or owner is solver.neighbours:
                rows = np.zeros((n_ghosts,) + a.shape[1:], a.dtype)
            else:
                rows = self._exchange(a, self.send, self.counts, self.recv_counts, "rebuild")
            self._append(owner, name, a, n_own, rows)
        self._resized(solver)

    # --- checkpoints ---------------------------------------------------------------------
    def gathered_state(self, solver) -> dict:
        """Solver.save_state of the whole set, ordered by particle id, without the neighbour
        lists (a restore builds them), so that any number of ranks can restore it. Its particle
        arrays are the collective callables of gather.in_id_order (checkpoint.write_tree on
        rank 0, drain elsewhere), so rank 0 holds one gathered array at a time."""
        from sph_core.distributed.gather import in_id_order

        f = solver.fields
        names = [(solver.particles, name) for name in PARTICLE_STATE]
        names += [(f, name) for name in f.names(CARRIED, KEPT)] + [(solver.neighbours, "pair_count")]
        state = in_id_order(solver, {name: (lambda owner=owner, name=name: self._get(owner, name)[: self.n_own])
                                     for owner, name in names})
        state |= solver.walls.state()
        state["source_speed"] = solver.jets.speed.copy()
        state["t"], state["steps"], state["removed"] = solver.t, solver.steps, self.sum(solver.removed)
        state["last_reorder"] = solver.neighbours.last_reorder
        return state

    def restore(self, solver, state: dict) -> None:
        """Solver.restore_state from a checkpoint of any number of ranks: the rows in this rank's
        box, then ghosts and lists."""
        p, f, nb = solver.particles, solver.fields, solver.neighbours
        mine = self.boxes.owner(state["pos"]) == self.rank
        for name in PARTICLE_STATE:
            setattr(p, name, state[name][mine].copy())
        for name in f.names(CARRIED, KEPT):
            if name in state:
                f.set(name, state[name][mine].copy())
        f.resize(p.n)
        nb.pair_count = state["pair_count"][mine].copy() if "pair_count" in state else np.zeros(p.n, np.int32)
        solver.walls.restore(state)
        if "source_speed" in state:
            solver.jets.speed = state["source_speed"].copy()
        solver.t, solver.steps = state["t"], state["steps"]
        solver.removed = state["removed"] if self.rank == 0 else 0  # their sum is the run's
        nb.last_reorder = state.get("last_reorder", solver.steps)
        nb.pos_built = nb.pos_built[:0]
        self.n_own = p.n
        self.rebuild(solver, solver.steps, may_reorder=False)  # acc, a sort buffer, is live here

    # --- global quantities -------------------------------------------------------------
    def _reduce(self, x, op: str):
        t0 = time.perf_counter()
        out = super()._reduce(x, op)
        self.wait_s += time.perf_counter() - t0
        return out

    def reset_counters(self) -> None:
        """Timers and counts from zero (at the start, and after a bench's warm-up): seconds in
        halo exchanges and in global reductions, bytes sent to other ranks, particles that came
        from them, list rebuilds, rebalances, and this rank's own work since the balance check
        with (wall time, exchange + wait seconds) at the last update."""
        self.exchange_s = self.wait_s = 0.0
        self.bytes_sent = {"refresh": 0, "rebuild": 0}
        self.migrated = self.rebuilds = self.rebalances = 0
        self.work_s, self._since_check, self._last_update = 0.0, 0, None

    def summary(self, steps: int | None = None) -> dict:
        """run.json's figures of the ranks (on rank 0; {} elsewhere): count, particles owned and
        ghosts on each, the seconds each spent in halo exchanges and in global reductions (where
        a rank waits for the slowest), list rebuilds, particles migrated to it and the bytes it
        sent (ghost refreshes within steps, rebuilds); with steps, those per step as well."""
        keys = ("n_own", "ghosts", "exchange_s", "wait_s", "migrated", "refresh_bytes", "rebuild_bytes")
        mine = (self.n_own, self.ghosts, self.exchange_s, self.wait_s, self.migrated, self.bytes_sent["refresh"],
                self.bytes_sent["rebuild"])
        got = self.comm.gather(mine, root=0)
        if self.rank != 0:
            return {}
        by = dict(zip(keys, map(list, zip(*got))))
        out = {"ranks": self.size, "owned_by_rank": by["n_own"], "ghosts_by_rank": by["ghosts"],
               "exchange_s_by_rank": by["exchange_s"], "reduce_wait_s_by_rank": by["wait_s"],
               "list_rebuilds": self.rebuilds, "rebalances": self.rebalances, "migrated_by_rank": by["migrated"],
               "refresh_bytes_by_rank": by["refresh_bytes"], "rebuild_bytes_by_rank": by["rebuild_bytes"]}
        if steps:
            out |= {"exchange_ms_per_step": [1e3 * x / steps for x in by["exchange_s"]],
                    "reduce_wait_ms_per_step": [1e3 * x / steps for x in by["wait_s"]],
                    "halo_bytes_per_step": [(a + b) / steps for a, b in zip(by["refresh_bytes"], by["rebuild_bytes"])]}
        return out
