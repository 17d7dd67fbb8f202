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


@dataclass(frozen=True)
class Range:
    """The values a ship or schedule parameter may take: low <= value <= high (low = 0: > 0 where
    `positive`, else >= 0), with the reason for the bounds, for messages (docs/scenes.md lists them)."""

    low: float
    high: float
    unit: str
    why: str
    positive: bool = True


# Wide enough for any real ship or laboratory model, tight enough to refuse what cannot run.
RANGES = {
    "ship_mass": Range(1.0e-3, 1.0e10, "kg", "the largest ship afloat ~ 6.6e8 kg; a gram-scale model at least"),
    "added_mass": Range(0.0, 1.0e10, "kg", "of the order of the ship's mass, at most 1e10 kg"),
    "lateral_area": Range(0.0, 1.0e5, "m2", "the largest hull, 460 m x 25 m, ~ 1.2e4 m2"),
    "drag_coefficient": Range(0.0, 10.0, "1", "sway drag of hulls and bluff bodies is 0.5 to 3"),
    "tunnel_diameter": Range(1.0e-3, 20.0, "m", "model tunnels are ~ 0.05 m, the largest ~ 4 m"),
    "water_density": Range(900.0, 1300.0, "kg/m3", "fresh water 1000, sea water 1025, the densest brine ~ 1240"),
    "section_scale": Range(0.0, 1.0e6, "1", "a 460 m ship over a 1 mm section is 4.6e5", positive=False),
    "max_substep": Range(1.0e-4, 3600.0, "s", "the sway's time scales: seconds for models, minutes for ships"),
    "thruster_power": Range(0.0, 1.0e9, "W", "bow thrusters ~ 5 MW, the largest main engines ~ 80 MW",
                            positive=False),
    "power_ramp_time": Range(0.0, 1.0e6, "s", "a coupled run lasts at most 1e6 s", positive=False),
}
"""The range of each ShipParameters field and of the power schedule's thruster_power, power_ramp_time."""


def parameter_problem(name: str, value: object) -> str | None:
    """Why `value` cannot be the ship parameter `name` ("must be positive"), or None if it can:
    a ShipParameters field, or thruster_power or power_ramp_time of the schedule."""
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        return "must be a finite number"
    r = RANGES[name]
    unit = "" if r.unit == "1" else f" {r.unit}"
    if r.positive and value <= 0.0:
        return "must be positive"
    if not r.positive and value < 0.0:
        return "must not be negative"
    if value < r.low:
        return f"must be >= {r.low:g}{unit} ({r.why})"
    if value > r.high:
        return f"must be <= {r.high:g}{unit} ({r.why})"
    return None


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
