"""Distributed runs: one scene over many MPI ranks (mpi4py).

Each rank owns the particles of one box of a recursive coordinate bisection (decompose.py) and
holds copies (ghosts) of the other ranks' particles within the neighbour lists' reach of its box
(halo.py); the step's passes run over the owned particles and the ghosts' fields are refreshed
from their owners after each pass that wrote them. A run not started by mpiexec (or on one rank)
never imports mpi4py and steps exactly as before."""
from __future__ import annotations

import os

from sph_core.schema import UsageError

# set by the launchers of MPICH (hydra), Intel MPI, Open MPI and PMIx-based ones (srun): the size of
# the job this process was started in
SIZE_VARIABLES = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE")
RANK_VARIABLES = ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "PMIX_RANK")


def _launcher_number(names, default: int) -> int:
    for name in names:
        value = os.environ.get(name, "")
        if value.isdigit():
            return int(value)
    return default


def launched_size() -> int:
    """How many ranks the launcher started, from its environment (1 without a launcher)."""
    return _launcher_number(SIZE_VARIABLES, 1)


def launched_rank() -> int:
    """This process's rank in the launcher's job (0 without a launcher)."""
    return _launcher_number(RANK_VARIABLES, 0)


def abort(code: int) -> None:
    """End every rank of the job at once (a rank that failed alone: the others would wait for it
    for ever in their next exchange)."""
    from mpi4py import MPI

    MPI.COMM_WORLD.Abort(code)


def world():
    """MPI.COMM_WORLD when this process is one of several ranks, else None (mpi4py not imported)."""
    if launched_size() <= 1:
        return None
    try:
        from mpi4py import MPI
    except ImportError as e:
        raise UsageError(f"started as one of {launched_size()} MPI ranks, but mpi4py does not import ({e}): "
                         "pip install 'kolk[mpi]' (or mpi4py built against your site's MPI)") from None
    comm = MPI.COMM_WORLD
    if comm.size != launched_size():
        raise UsageError(f"the launcher started {launched_size()} ranks but MPI sees {comm.size}: mpi4py is "
                         f"built for another MPI than the mpiexec that started it ({MPI.Get_library_version()[:40]!r})")
    return comm if comm.size > 1 else None
