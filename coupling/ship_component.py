"""The native ship sway model (ship_dynamics.sway) as a coupled component.

Inputs (both optional):
    hydro_force  [N]  SPH force on the hull section along the thrust axis; scaled by
                      ShipParameters.section_scale, held over each step (0 until set)
    power        [W]  thruster power; once set it replaces the schedule, held over each step
Outputs, at the current time:
    velocity [m/s], displacement [m] (positive along the thrust), thrust [N], jet_velocity [m/s]
"""
from __future__ import annotations

import math
from typing import Any, Mapping

from coupling.component import Component, ComponentError, Port, Value
from ship_dynamics.brix import jet_velocity
from ship_dynamics.parameters import ShipParameters
from ship_dynamics.power import PowerSchedule, constant_power
from ship_dynamics.sway import SwayState, advance_sway, thruster_thrust

SHIP_PORTS = (
    Port("hydro_force", "N", "in", description="SPH force on the hull section, thrust direction positive"),
    Port("power", "W", "in", description="thruster power; overrides the schedule once set"),
    Port("velocity", "m/s", "out", description="sway velocity, thrust direction positive"),
    Port("displacement", "m", "out", description="sway displacement from the start position"),
    Port("thrust", "N", "out", description="bow-thruster thrust, eqs. 18-19"),
    Port("jet_velocity", "m/s", "out", description="thruster jet velocity, eq. 18"),
)
"""The ship's ports; an FMU-backed ship offers those its mapping table names."""


def finite_input(component: str, port: str, value: Value) -> float:
    """An input value as a finite float, or ComponentError naming the component and the port."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ComponentError(f"component {component!r}: input {port!r} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ComponentError(f"component {component!r}: input {port!r} must be finite, got {number!r}")
    return number


class ShipSway(Component):
    """Sway of a ship under its bow thruster (seed eqs. 18-21), integrated by RK4 in advance()."""

    def __init__(
        self,
        params: ShipParameters | None = None,
        schedule: PowerSchedule | None = None,
        name: str = "ship",
    ) -> None:
        self.params = ShipParameters() if params is None else params
        self.schedule = constant_power() if schedule is None else schedule
        self.name = name
        self._time = 0.0
        self._state = SwayState()
        self._hydro_force = 0.0
        self._power_input: float | None = None  # None: the schedule drives the thruster

    @property
    def time(self) -> float:
        """Current time [s]."""
        return self._time

    def ports(self) -> list[Port]:
        return list(SHIP_PORTS)

    def initialise(self, t0: float) -> None:
        if not math.isfinite(t0):
            raise ComponentError(f"component {self.name!r}: start time must be finite, got {t0!r}")
        self._time = float(t0)
        self._state = SwayState()
        self._hydro_force = 0.0
        self._power_input = None

    def set_inputs(self, values: Mapping[str, Value]) -> None:
        self.check_input_names(values)
        if "hydro_force" in values:
            self._hydro_force = finite_input(self.name, "hydro_force", values["hydro_force"])
        if "power" in values:
            power = finite_input(self.name, "power", values["power"])
            if power < 0.0:
                raise ComponentError(f"component {self.name!r}: input 'power' must not be negative, got {power} W")
            self._power_input = power

    def power_at(self, t: float) -> float:
        """Thruster power in effect at time t [W]: the input once set, else the schedule."""
        return self.schedule.power_at(t) if self._power_input is None else self._power_input

    def advance(self, t: float, dt: float) -> None:
        if not (math.isfinite(t) and math.isfinite(dt) and dt > 0.0):
            raise ComponentError(f"component {self.name!r}: bad step t = {t!r}, dt = {dt!r}")
        self.check_advance_time(t)
        self._state = advance_sway(self.params, self._state, t, dt, self.power_at, self._hydro_force)
        self._time = t + dt

    def get_outputs(self) -> dict[str, Value]:
        power = self.power_at(self._time)
        return {
            "velocity": self._state.velocity,
            "displacement": self._state.displacement,
            "thrust": thruster_thrust(self.params, power),
            "jet_velocity": jet_velocity(power, self.params.tunnel_diameter, self.params.water_density),
        }

    def save_state(self) -> Any:
        return (self._time, self._state, self._hydro_force, self._power_input)

    def restore_state(self, state: Any) -> None:
        self._time, self._state, self._hydro_force, self._power_input = state
