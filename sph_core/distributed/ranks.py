"""What a run loop needs to know of the ranks it runs on: on several MPI ranks rank 0 writes the
outputs and the log, decisions taken from one rank's clock or signals are shared, and sums and
maxima are global. On one rank every call here is the plain serial one."""
from __future__ import annotations

from sph_core.interrupt import Interrupted
from sph_core.schema import SceneError, UsageError


class Quiet:
    """Stands in for the writer and the log on ranks other than 0: every call does nothing."""

    n_snapshots = 0

    def __getattr__(self, name):
        return lambda *args, **kwargs: None


def collective_error(e: BaseException | None) -> bool:
    """Whether an error ends the run on every rank at once (its check is global) rather than on
    one rank alone (a bug, a full disk on rank 0, a second Ctrl-C)."""
    from sph_core.solver import SimulationError

    return e is None or isinstance(e, (SimulationError, Interrupted, UsageError, SceneError))


class AgreedStop:
    """A stop request that every rank sees at the same step: one MPI reduction a call."""

    def __init__(self, stop, world):
        self.stop, self.world = stop, world

    def __call__(self) -> bool:
        return self.world.any(self.stop())

    @property
    def signum(self):
        return getattr(self.stop, "signum", None)


class World:
    """The ranks of a communicator (None: one rank): sums, maxima and decisions shared."""

    def __init__(self, comm):
        self.comm = comm
        self.root = comm is None or comm.rank == 0

    def _reduce(self, x, op: str):
        if self.comm is None:
            return x
        from mpi4py import MPI

        return self.comm.allreduce(x, op=getattr(MPI, op))

    def sum(self, x):
        return self._reduce(x, "SUM")

    def max(self, x):
        return self._reduce(x, "MAX")

    def min(self, x):
        return self._reduce(x, "MIN")

    def gather_rows(self, a):
        """Every rank's rows of a, concatenated on rank 0 (None elsewhere); a itself on one rank."""
        if self.comm is None:
            return a
        from sph_core.distributed.gather import gather_rows

        return gather_rows(self.comm, a)

    def any(self, x) -> bool:
        return bool(self._reduce(bool(x), "LOR"))

    def first(self, x):
        """Rank 0's value of x on every rank (a decision from its clock)."""
        return x if self.comm is None else self.comm.bcast(x, root=0)

    def agreed(self, stop):
        """stop() made collective: true on every rank once it is true on any."""
        return stop if self.comm is None else AgreedStop(stop, self)

    def together(self, failure: BaseException | None) -> bool:
        """Whether every rank is where this one is (no failure, or one every rank meets): then
        collective calls are safe."""
        return self.comm is None or collective_error(failure)


class Ranks(World):
    """The solver's ranks (its halo's communicator), or one rank."""

    def __init__(self, solver):
        self.solver, self.halo = solver, solver.halo
        super().__init__(None if self.halo is None else self.halo.comm)

    def snapshot(self, writer) -> None:
        """writer.snapshot of the solver, collective: on several ranks the whole set is gathered
        on rank 0 one array at a time (output.snapshot_columns), the others send their parts."""
        if self.root:
            writer.snapshot(self.solver)
        else:
            from sph_core.checkpoint import drain
            from sph_core.output import snapshot_columns

            drain(snapshot_columns(self.solver))

    def note(self) -> str:
        return "" if self.halo is None else f"; on {self.halo.size} MPI ranks"

    def summary(self, steps: int | None = None) -> dict:
        """What run.json says of the ranks (nothing on one rank); with steps, per step too."""
        return {} if self.halo is None else self.halo.summary(steps)
