"""The whole particle set in particle-id order, one array at a time, for the files a run writes:
on several ranks gathered on rank 0, so a run on several ranks writes the files a run on one
writes, and rank 0 holds one gathered array at a time rather than the whole set."""
from __future__ import annotations

import numpy as np


def gather_rows(comm, a: np.ndarray):
    """The rows of every rank's `a`, concatenated in rank order on rank 0 (None elsewhere)."""
    counts = comm.gather(a.shape[0], root=0)
    send = np.ascontiguousarray(a)
    send = send.view(np.uint8) if a.dtype == np.bool_ else send
    if comm.rank != 0:
        comm.Gatherv(send, None, root=0)
        return None
    out = np.empty((sum(counts),) + a.shape[1:], a.dtype)
    row = int(np.prod(a.shape[1:], dtype=np.int64))
    comm.Gatherv(send, [out.view(np.uint8) if a.dtype == np.bool_ else out, np.asarray(counts) * row], root=0)
    return out


CHUNK_ROWS = 1 << 19  # rows of an array that rank 0 receives at a time


def in_id_order(solver, arrays: dict) -> dict:
    """{name: callable giving this rank's owned rows} -> {name: callable giving the whole set's
    rows in particle-id order}. On one rank a reordering. On several a gather on rank 0 (None
    elsewhere), collective: every rank calls them in the dict's order (write_h5 on rank 0,
    checkpoint.drain on the others). Rank 0 receives CHUNK_ROWS rows at a time, each in its place,
    so it holds the one array it writes and little more."""
    n, halo = solver.owned(), solver.halo
    ids = solver.particles.ids[:n]
    if halo is None:
        order = np.argsort(ids, kind="stable") if np.any(np.diff(ids) < 0) else slice(None)
        return {name: (lambda get=get: a if not (a := get()).size else a[order]) for name, get in arrays.items()}
    from mpi4py import MPI

    comm = halo.comm
    present = np.zeros(comm.allreduce(int(ids.max()) + 1 if n else 0, op=MPI.MAX), np.uint8)
    present[ids] = 1
    comm.Allreduce(MPI.IN_PLACE, present, op=MPI.SUM)  # ids are unique over the ranks
    place = np.cumsum(present, dtype=np.int64)[ids] - 1  # this rank's rows' places in the whole set
    del present
    by_place = np.argsort(place, kind="stable")
    place = place[by_place]  # ascending
    total = comm.allreduce(n)

    def gathered(a: np.ndarray):
        if not comm.allreduce(a.shape[0] == n and (a.size > 0 or n == 0), op=MPI.LAND):
            return a if comm.rank == 0 else None  # an array no effect of the scene allocates
        out = np.empty((total,) + a.shape[1:], a.dtype) if comm.rank == 0 else None
        for start in range(0, total, CHUNK_ROWS):
            lo, hi = np.searchsorted(place, [start, start + CHUNK_ROWS])
            rows, where = gather_rows(comm, a[by_place[lo:hi]]), gather_rows(comm, place[lo:hi])
            if comm.rank == 0:
                out[where] = rows
        return out

    return {name: (lambda get=get: gathered(get())) for name, get in arrays.items()}
