"""Parameters of the sway model of a ship under a bow thruster (seed sec. 4.1, eqs. 18-21).

Each default is the seed's value and is held here only. This module, brix, power, sway and units
use the standard library alone and import each other relatively: the FMU export bundles them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class ShipParameters:
    """Ship, thruster and water properties for eqs. 18-21, plus the integrator's substep."""

    ship_mass: float = 1.0e8  # M_s, ship mass [kg]
    added_mass: float = 1.0e8  # M_h, sway added mass [kg]; the seed takes M_h = M_s
    lateral_area: float = 4000.0  # A_s, underwater lateral area [m^2]
    drag_coefficient: float = 1.0  # C_D, sway drag coefficient [1]
    tunnel_diameter: float = 3.0  # D, bow-thruster tunnel diameter [m]
    water_density: float = 1025.0  # rho, sea water density [kg/m^3]
    section_scale: float = 1.0  # ship force / force on the SPH section, e.g. ship length / section length [1]
    max_substep: float = 0.5  # longest RK4 substep inside one advance [s]

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            problem = parameter_problem(f.name, value)
            if problem is not None:
                raise ValueError(f"ShipParameters.{f.name} {problem}, got {value!r}")

    @property
    def total_mass(self) -> float:
        """M_s + M_h, the mass that eq. 21 accelerates [kg]."""
        return self.ship_mass + self.added_mass


def parameter_problem(name: str, value: object) -> str | None:
    """Why `value` cannot be the ShipParameters field `name` ("must be positive"), or None if it can."""
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        return "must be a finite number"
    if name == "section_scale":
        return "must not be negative" if value < 0.0 else None
    return "must be positive" if value <= 0.0 else None


PARAMETER_UNITS = {
    "ship_mass": "kg",
    "added_mass": "kg",
    "lateral_area": "m2",
    "drag_coefficient": "1",
    "tunnel_diameter": "m",
    "water_density": "kg/m3",
    "section_scale": "1",
    "max_substep": "s",
}
"""SI unit of each ShipParameters field, as the FMU declares it."""
