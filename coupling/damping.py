"""A linear damping force: an analytic stand-in for the SPH fluid, to test the coupling with known answers.

    F = -c u

u [m/s] is the velocity the fluid sees (of the hull, in place of seed sec. 4.1's SPH hull
force) and c [N s/m] the damping coefficient. A ship of mass M = M_s + M_h under constant thrust T
and this force alone has v(t) = (T / c) (1 - exp(-c t / M)).

Inputs: velocity [m/s], required, of `size` values. Outputs: force [N], same size, at the
component's current time. The input is a line over each step, u(t') = u + slope (t' - t), from
set_inputs (u at the time it is called) and set_input_slopes; set_inputs alone holds it.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from coupling.component import Component, ComponentError, Port, Value


class LinearDamping(Component):
    """Force -c u on a body moving with velocity u; no state but the time and the input line."""

    def __init__(self, coefficient: float, size: int = 1, name: str = "damping") -> None:
        if not (math.isfinite(coefficient) and coefficient >= 0.0):
            raise ComponentError(f"component {name!r}: damping coefficient must be finite and >= 0, got {coefficient!r}")
        if size < 1:
            raise ComponentError(f"component {name!r}: size must be >= 1, got {size!r}")
        self.coefficient = float(coefficient)  # c [N s/m]
        self.size = size
        self.name = name
        self._time = 0.0
        self._line_start = 0.0  # time at which the input line has value self._velocity [s]
        self._velocity = np.zeros(size)  # [m/s]
        self._slope = np.zeros(size)  # [m/s^2]

    @property
    def time(self) -> float:
        """Current time [s]."""
        return self._time

    def ports(self) -> list[Port]:
        return [
            Port("velocity", "m/s", "in", self.size, required=True, description="velocity of the damped body"),
            Port("force", "N", "out", self.size, description="damping force -c u on the body"),
        ]

    def initialise(self, t0: float) -> None:
        self._time = self._line_start = float(t0)
        self._velocity = np.zeros(self.size)
        self._slope = np.zeros(self.size)

    def _vector(self, port: str, value: Value) -> np.ndarray:
        v = np.array(value, dtype=np.float64).reshape(-1)
        if v.size != self.size or not np.all(np.isfinite(v)):
            raise ComponentError(f"component {self.name!r}: input {port!r} must be {self.size} finite number(s), got {value!r}")
        return v

    def set_inputs(self, values: Mapping[str, Value]) -> None:
        self.check_input_names(values)
        if "velocity" in values:
            self._velocity = self._vector("velocity", values["velocity"])
            self._slope = np.zeros(self.size)
            self._line_start = self._time

    def set_input_slopes(self, slopes: Mapping[str, Value]) -> None:
        """Rates of change [per s] of the inputs last set, for the step that follows."""
        self.check_input_names(slopes)
        if "velocity" in slopes:
            self._slope = self._vector("velocity", slopes["velocity"])

    def advance(self, t: float, dt: float) -> None:
        if not dt > 0.0:
            raise ComponentError(f"component {self.name!r}: bad step t = {t!r}, dt = {dt!r}")
        self.check_advance_time(t)
        self._time = t + dt

    def get_outputs(self) -> dict[str, Value]:
        velocity = self._velocity + self._slope * (self._time - self._line_start)
        force = -self.coefficient * velocity
        return {"force": float(force[0]) if self.size == 1 else force}

    def save_state(self) -> Any:
        return (self._time, self._line_start, self._velocity.copy(), self._slope.copy())

    def restore_state(self, state: Any) -> None:
        self._time, self._line_start, velocity, slope = state
        self._velocity, self._slope = velocity.copy(), slope.copy()
