"""A component that lives on MPI rank 0 of a coupled run over several ranks (a ship, an FMU, a
paddle): rank 0 builds and steps it; every rank runs the same master and sees the same outputs,
broadcast from rank 0 after each macro step, so the SPH component, split over all ranks, gets the
same inputs everywhere. On other ranks every call that would step or write is a no-op."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

from coupling.component import Component, Port, Value
from sph_core.schema import SceneError


class OnRankZero(Component):
    def __init__(self, comm, name: str, build: Callable[[], Component]):
        """build() makes the component on rank 0; its ports (or the error it raised) reach the
        other ranks, which raise the same error: a scene that fails to build fails everywhere."""
        self.comm, self.name = comm, name
        self.inner = None
        info, failed = None, None
        if comm.rank == 0:
            try:
                self.inner = build()
                info = (self.inner.ports(), self.inner.accepts_slopes, self.inner.checkpoint_problem())
            except Exception as e:  # noqa: BLE001 - passed on, raised on every rank
                failed = e
        info, error = comm.bcast((info, None if failed is None else (type(failed), str(failed))), root=0)
        if failed is not None:
            raise failed
        if error is not None:
            kind, text = error
            raise kind(text) if issubclass(kind, SceneError) else SceneError(text)
        self._ports, self._slopes, self._problem = info
        self._t = 0.0

    @property
    def root(self) -> bool:
        return self.comm.rank == 0

    def ports(self) -> list[Port]:
        return list(self._ports)

    @property
    def accepts_slopes(self) -> bool:
        return self._slopes

    def checkpoint_problem(self) -> str | None:
        return self._problem

    @property
    def time(self) -> float:
        return self.inner.time if self.root else self._t

    def initialise(self, t0: float) -> None:
        self._t = t0
        if self.root:
            self.inner.initialise(t0)

    def set_inputs(self, values: Mapping[str, Value]) -> None:
        if self.root:
            self.inner.set_inputs(values)

    def set_input_slopes(self, slopes: Mapping[str, Value]) -> None:
        if self.root:
            self.inner.set_input_slopes(slopes)

    def advance(self, t: float, dt: float) -> None:
        self._t = t + dt
        if self.root:
            self.inner.advance(t, dt)

    def get_outputs(self) -> dict[str, Value]:
        return self.comm.bcast(self.inner.get_outputs() if self.root else None, root=0)

    def save_state(self) -> Any:
        return self.inner.save_state() if self.root else None

    def restore_state(self, state: Any) -> None:
        if self.root:
            self.inner.restore_state(state)

    def finalise(self) -> None:
        if self.root:
            self.inner.finalise()

    def checkpoint(self) -> dict[str, Any]:
        return self.inner.checkpoint() if self.root else {}

    def resume(self, state: dict[str, Any], start_time: float) -> None:
        if self.root:
            self.inner.resume(state, start_time)
        self._t = self.comm.bcast(self.inner.time if self.root else None, root=0)

    def set_output(self, folder: Path) -> None:
        if self.root:
            self.inner.set_output(folder)

    @property
    def snapshots(self) -> int:
        return self.comm.bcast(self.inner.snapshots if self.root else None, root=0)

    def particle_stats(self) -> dict | None:
        return None
