"""The lifecycle every coupled component follows (ship, paddle, SPH, FMU, stand-ins).

initialise -> (set_inputs -> advance -> get_outputs)* -> finalise, with save_state /
restore_state so a master algorithm can retry a macro step, and checkpoint / resume (in place of
initialise) so a stopped run goes on from a file. Data cross between
components only by port name; every port declares its unit.
"""
from __future__ import annotations

import pickle
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

Value = float | np.ndarray

TIME_TOLERANCE = 1e-9  # relative mismatch allowed between advance's t and the component's time [-]


class ComponentError(RuntimeError):
    """A component cannot go on; the message names the component and what failed."""


@dataclass(frozen=True)
class Port:
    name: str
    unit: str  # SI unit string, "1" for dimensionless
    direction: str  # "in" or "out"
    size: int = 1  # number of scalars carried (1 for a scalar, 2 or 3 for a vector)
    required: bool = False  # an input that must be connected
    description: str = ""

    def __post_init__(self) -> None:
        if self.direction not in ("in", "out"):
            raise ValueError(f"port {self.name}: direction must be 'in' or 'out', got {self.direction!r}")


class Component(ABC):
    """A co-simulation participant. Subclasses declare ports and step explicitly.

    Beyond the abstract lifecycle, the master and run_cosim use only what is declared here;
    the defaults suit a component that holds its inputs, writes no files and has no particles.
    """

    name: str = "component"

    @abstractmethod
    def ports(self) -> list[Port]:
        """All input and output ports of this component."""

    def initialise(self, t0: float) -> None:
        """Prepare for stepping from time t0 [s]."""

    @abstractmethod
    def set_inputs(self, values: Mapping[str, Value]) -> None:
        """Set input ports by name; unknown names raise ComponentError."""

    @abstractmethod
    def advance(self, t: float, dt: float) -> None:
        """Advance the component's state from t to t + dt [s]."""

    @abstractmethod
    def get_outputs(self) -> dict[str, Value]:
        """Current values of all output ports, by name."""

    @abstractmethod
    def save_state(self) -> Any:
        """An opaque snapshot of the state, for restore_state."""

    @abstractmethod
    def restore_state(self, state: Any) -> None:
        """Return to a state saved earlier by save_state."""

    def finalise(self) -> None:
        """Release resources; the component is not stepped afterwards."""

    def checkpoint(self) -> dict[str, Any]:
        """The state for a checkpoint file, as {name: array, number or str} (a name may hold "/"),
        from which resume goes on bit for bit. By default save_state(), pickled: a component whose
        state pickles needs nothing more; one that cannot says why in checkpoint_problem."""
        try:
            data = pickle.dumps(self.save_state())
        except (pickle.PicklingError, TypeError, AttributeError) as e:
            raise ComponentError(f"component {self.name!r} ({type(self).__name__}): its save_state() does not "
                                 f"pickle ({e}): give it checkpoint() and resume() to write checkpoints") from None
        return {"pickled_state": np.frombuffer(data, dtype=np.uint8)}

    def resume(self, state: dict[str, Any], start_time: float) -> None:
        """Go on from what checkpoint() gave, in place of initialise (the run began at start_time)."""
        self.initialise(start_time)
        try:
            saved = pickle.loads(np.asarray(state["pickled_state"], dtype=np.uint8).tobytes())
        except (KeyError, pickle.UnpicklingError, EOFError, AttributeError, ImportError) as e:
            raise ComponentError(f"component {self.name!r}: the checkpoint holds no state of it "
                                 f"({type(e).__name__}: {e})") from None
        self.restore_state(saved)

    def checkpoint_problem(self) -> str | None:
        """None where checkpoint() works; else why not and what the user can do (said at the start
        of a run that asks for checkpoints)."""
        return None

    @property
    def time(self) -> float:
        """Current time [s], for check_advance_time; a component that calls that check defines it."""
        raise ComponentError(f"component {self.name!r} ({type(self).__name__}) does not report its time: "
                             "give it a time property to use check_advance_time")

    @property
    def accepts_slopes(self) -> bool:
        """Whether set_input_slopes is implemented: the master then passes each input over a macro
        step as a line (set_inputs at t, then the slopes) instead of holding its mean."""
        return type(self).set_input_slopes is not Component.set_input_slopes

    def set_input_slopes(self, slopes: Mapping[str, Value]) -> None:
        """Rates of change [unit/s] of the inputs last set, for the coming step (see accepts_slopes)."""
        raise ComponentError(f"component {self.name!r} holds its inputs over a step; it takes no slopes")

    def set_output(self, folder: Path) -> None:
        """Folder for the component's own files (e.g. SPH snapshots); by default it writes none."""

    @property
    def snapshots(self) -> int:
        """How many snapshots of its own the component has written (set_output); a coupled run
        writes a checkpoint after each macro step in which this grew."""
        return 0

    def particle_stats(self) -> dict | None:
        """{"particles", "steps", "removed", "steps_by_threads"} of a particle solver behind the component,
        for the run summary; None for a component without particles."""
        return None

    # helpers shared by implementations
    def port(self, name: str) -> Port:
        for p in self.ports():
            if p.name == name:
                return p
        raise ComponentError(f"component {self.name!r} has no port {name!r}")

    def check_advance_time(self, t: float) -> None:
        """Refuse advance(t, dt) unless t is the component's time, up to round-off in the caller's clock."""
        if abs(t - self.time) > TIME_TOLERANCE * max(1.0, abs(t)):
            raise ComponentError(
                f"component {self.name!r}: asked to advance from t = {t!r} s but it is at {self.time!r} s"
            )

    def check_input_names(self, values: Mapping[str, Value]) -> None:
        inputs = {p.name for p in self.ports() if p.direction == "in"}
        unknown = sorted(set(values) - inputs)
        if unknown:
            raise ComponentError(
                f"component {self.name!r} has no input port(s) {unknown}; inputs are {sorted(inputs)}"
            )
