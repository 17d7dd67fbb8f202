"""The master algorithm: components advanced by a fixed macro step H, exchanging port values between steps.

Order (MasterSettings.order):
- "gauss-seidel": components advance one after another in MasterSettings.sequence; each reads the
  freshest outputs, i.e. those at t + H of components already advanced in this macro step.
- "jacobi": every component reads the outputs at t, so all could advance concurrently (they
  run one after another here, which gives the same result).

Inputs inside a macro step (MasterSettings.inputs), per connection, from its exchanged values:
- "hold": the latest exchanged value, constant over the step.
- "extrapolate": the line through the last two exchanged values (at t - H and t, or, for a
  source already advanced under Gauss-Seidel, at t and t + H; on the first step a source not yet
  advanced has one value only and is held).
How a component receives the line:
- one that accepts slopes (Component.accepts_slopes: it implements set_input_slopes) gets
  set_inputs(value at t) and then set_input_slopes(slope per second) and evaluates
  u(t') = u(t) + slope (t' - t) itself, e.g. at each of its own sub-steps (a subcycling SPH
  component; coupling.damping.LinearDamping);
- any other component holds its inputs over a step, so it gets the line's mean over the step
  (its value at t + H/2): the constant with the same time integral, which is what an integrating
  component such as the ship (velocity from force) needs.

Start: every component is initialised at start_time, then one pass in sequence order sets each
component's inputs from the current outputs, so the values recorded at start_time are consistent
along the sequence. The value of every connection (its source output) is recorded at start_time
and after every macro step, in SignalRecord, and so is every probe (an output recorded without
feeding an input).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from coupling.component import Component, ComponentError, Value
from coupling.connections import Connection, Probe

ORDERS = ("gauss-seidel", "jacobi")
INPUT_MODES = ("hold", "extrapolate")


@dataclass(frozen=True)
class MasterSettings:
    macro_step: float  # H, the fixed communication step [s]
    steps: int  # number of macro steps from start_time
    sequence: tuple[str, ...]  # component names, in the order they advance (Gauss-Seidel) or are called
    order: str = "gauss-seidel"  # one of ORDERS
    inputs: str = "hold"  # one of INPUT_MODES
    start_time: float = 0.0  # [s]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.macro_step) and self.macro_step > 0.0):
            raise ValueError(f"macro_step must be finite and > 0, got {self.macro_step!r}")
        if self.order not in ORDERS or self.inputs not in INPUT_MODES:
            raise ValueError(f"order must be one of {ORDERS} and inputs one of {INPUT_MODES}")

    def time(self, n: int) -> float:
        """t_n = start_time + n H [s], computed without accumulating round-off."""
        return self.start_time + n * self.macro_step


@dataclass(frozen=True)
class MasterState:
    """Where the master stands after n macro steps: the values exchanged at t_n (now) and at
    t_(n-1) (before; None at the start), from which it feeds the inputs of the next step."""

    n: int
    now: Mapping[str, Value]
    before: Mapping[str, Value] | None


@dataclass
class SignalRecord:
    """Every connection's (and probe's) value at each exchange time; also kept when a run fails part way."""

    connections: Sequence[Connection | Probe]
    times: list[float] = field(default_factory=list)
    values: dict[str, list[Value]] = field(default_factory=dict)

    def append(self, t: float, exchanged: Mapping[str, Value]) -> None:
        self.times.append(t)
        for c in self.connections:
            self.values.setdefault(c.label, []).append(exchanged[c.label])

    def restore(self, arrays: Mapping[str, np.ndarray]) -> None:
        """The record as arrays() gave it."""
        self.times = [float(t) for t in np.atleast_1d(arrays["time"])]
        self.values = {c.label: list(np.asarray(arrays[c.label], dtype=np.float64)) for c in self.connections}

    def arrays(self) -> dict[str, np.ndarray]:
        """{"time": (n,), label: (n,) or (n, size)} as float64 arrays."""
        out = {"time": np.asarray(self.times, dtype=np.float64)}
        for c in self.connections:
            out[c.label] = np.asarray(self.values.get(c.label, []), dtype=np.float64)
        return out


def read_outputs(component: Component, wanted: Sequence[Connection], t: float) -> dict[str, Value]:
    """The outputs feeding `wanted`, by connection label, copied and checked for size and finiteness."""
    outputs = component.get_outputs()
    values: dict[str, Value] = {}
    for c in wanted:
        if c.source_port not in outputs:
            raise ComponentError(f"component {c.source!r}: get_outputs() at t = {t:g} s has no {c.source_port!r}")
        v = np.array(outputs[c.source_port], dtype=np.float64)
        if v.size != c.size:
            raise ComponentError(f"component {c.source!r}: output {c.source_port!r} at t = {t:g} s has "
                                 f"{v.size} value(s), its port declares {c.size}")
        if c.must_be_finite and not np.all(np.isfinite(v)):
            raise ComponentError(f"component {c.source!r}: output {c.source_port!r} at t = {t:g} s is not finite: {v}")
        values[c.label] = float(v.reshape(())) if c.size == 1 else v.reshape(c.size)
    return values


class Master:
    """Steps coupled components by a fixed macro step and records every exchanged signal."""

    def __init__(self, components: Mapping[str, Component], connections: Sequence[Connection],
                 settings: MasterSettings, probes: Sequence[Probe] = ()) -> None:
        if sorted(settings.sequence) != sorted(components):
            raise ValueError(f"sequence {list(settings.sequence)} must name each component once: {sorted(components)}")
        self.components = dict(components)
        self.connections = list(connections)
        self.settings = settings
        self._into = {name: [c for c in connections if c.target == name] for name in components}
        self._from = {name: [c for c in [*connections, *probes] if c.source == name] for name in components}
        self._takes_slopes = {name: comp.accepts_slopes for name, comp in components.items()}

    def _initial_exchange(self, t0: float) -> dict[str, Value]:
        """Initialise all components, then set inputs from current outputs in sequence order."""
        for name in self.settings.sequence:
            self.components[name].initialise(t0)
        exchanged: dict[str, Value] = {}
        for name in self.settings.sequence:
            into = self._into[name]
            unread = [c for c in into if c.label not in exchanged]
            for source in {c.source for c in unread}:
                exchanged.update(read_outputs(self.components[source], [c for c in unread if c.source == source], t0))
            self.components[name].set_inputs({c.target_port: exchanged[c.label] for c in into})
            exchanged.update(read_outputs(self.components[name], self._from[name], t0))
        return exchanged

    def _line(self, c: Connection, now: Mapping, before: Mapping | None, new: Mapping) -> tuple[Value, Value]:
        """(value at the step start t, slope [per s]) of connection c's input over the step."""
        H = self.settings.macro_step
        fresh = self.settings.order == "gauss-seidel" and c.label in new
        if self.settings.inputs == "hold":
            return (new[c.label] if fresh else now[c.label]), 0.0 * now[c.label]
        if fresh:
            return now[c.label], (new[c.label] - now[c.label]) / H
        if before is None:
            return now[c.label], 0.0 * now[c.label]
        return now[c.label], (now[c.label] - before[c.label]) / H

    def _feed(self, name: str, now: Mapping, before: Mapping | None, new: Mapping) -> None:
        component, H = self.components[name], self.settings.macro_step
        lines = {c.target_port: self._line(c, now, before, new) for c in self._into[name]}
        if self._takes_slopes[name]:
            component.set_inputs({port: start for port, (start, _) in lines.items()})
            component.set_input_slopes({port: slope for port, (_, slope) in lines.items()})
        else:
            component.set_inputs({port: start + 0.5 * H * slope for port, (start, slope) in lines.items()})

    def run(self, record: SignalRecord, on_step=None, start: MasterState | None = None,
            max_steps: int | None = None, stop=None) -> MasterState:
        """Initialise, take the macro steps up to settings.steps, finalise; record every exchange in
        `record`; on_step(state), if given, after each macro step. With `start` (a state on_step
        was given, the components resumed to it) go on from there instead of initialising. Take
        at most max_steps steps, and none once stop() is true. Returns the state reached."""
        s = self.settings
        try:
            if start is None:
                now = self._initial_exchange(s.start_time)
                record.append(s.start_time, now)
                start = MasterState(0, now, None)
            state = start
            for n in range(start.n, s.steps):
                if (max_steps is not None and n - start.n >= max_steps) or (stop is not None and stop()):
                    break
                now, before, t = state.now, state.before, s.time(n)
                new: dict[str, Value] = {}
                for name in s.sequence:
                    self._feed(name, now, before, new)
                    self.components[name].advance(t, s.macro_step)
                    new.update(read_outputs(self.components[name], self._from[name], t + s.macro_step))
                state = MasterState(n + 1, new, now)
                record.append(s.time(n + 1), new)
                if on_step is not None:
                    on_step(state)
        finally:
            for name in s.sequence:
                self.components[name].finalise()
        return state
