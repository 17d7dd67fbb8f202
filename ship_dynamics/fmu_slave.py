"""The ship sway model as a pythonfmu FMI 2.0 co-simulation slave. This file runs inside the FMU.

ship_dynamics.fmu_export builds the FMU: it bundles this file with a byte-for-byte copy of the
model modules (parameters, brix, power, sway, units) as the package `kolk_ship_model`, so the FMU
steps with the native model's code and needs no kolk installation. Variables: the parameters
(PARAMETER_UNITS, SCHEDULE_UNITS), INPUT_UNITS, use_power_input and OUTPUT_UNITS; start values
come from resources/ship_fmu_start.json.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

from kolk_ship_model.brix import jet_velocity
from kolk_ship_model.parameters import PARAMETER_UNITS, ShipParameters
from kolk_ship_model.power import RATED_POWER, linear_ramp
from kolk_ship_model.sway import SwayState, advance_sway, thruster_thrust
from kolk_ship_model.units import BASE_UNITS

START_FILE = "ship_fmu_start.json"  # start values of the parameters, written by the export
SCHEDULE_UNITS = {"thruster_power": "W", "power_ramp_time": "s"}
INPUT_UNITS = {"hydro_force": "N", "power": "W"}
OUTPUT_UNITS = {"velocity": "m/s", "displacement": "m", "thrust": "N", "jet_velocity": "m/s"}


class UnitReal(Real):
    """A pythonfmu Real that also declares its unit (pythonfmu 0.7 writes none); "1" declares none."""

    def __init__(self, name: str, unit: str, **kwargs):
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self) -> Element:
        node = super().to_xml()
        if self.unit != "1":
            node.find("Real").set("unit", self.unit)
        return node


class KolkShipSway(Fmi2Slave):
    """Sway of a ship under its bow thruster (seed eqs. 18-21), stepped by the native model code."""

    description = "kolk ship sway under a bow thruster (Ulrich & Rung, eqs. 18-21)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.5)  # a 600 s manoeuvre

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        start = {f.name: f.default for f in dataclasses.fields(ShipParameters)}
        start.update(thruster_power=RATED_POWER, power_ramp_time=0.0)
        start_file = Path(self.resources or ".") / START_FILE
        if start_file.is_file():
            start.update(json.loads(start_file.read_text()))
        for name, unit in {**PARAMETER_UNITS, **SCHEDULE_UNITS}.items():
            setattr(self, name, float(start[name]))
            self.register_variable(
                UnitReal(name, unit, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
            )
        for name, unit in INPUT_UNITS.items():
            setattr(self, name, 0.0)
            self.register_variable(UnitReal(name, unit, causality=Fmi2Causality.input))
        self.use_power_input = False
        self.register_variable(
            Boolean(
                "use_power_input",
                causality=Fmi2Causality.input,
                variability=Fmi2Variability.discrete,
                description="true: the power input drives the thruster; false: the power schedule",
            )
        )
        self._time = 0.0
        self._state = SwayState()
        for name, unit in OUTPUT_UNITS.items():
            self.register_variable(
                UnitReal(name, unit, causality=Fmi2Causality.output, getter=getattr(self, "_output_" + name))
            )

    # model
    def _params(self) -> ShipParameters:
        return ShipParameters(**{name: getattr(self, name) for name in PARAMETER_UNITS})

    def _power_at(self, t: float) -> float:
        if self.use_power_input:
            return self.power
        return linear_ramp(self.thruster_power, self.power_ramp_time).power_at(t)

    def _output_velocity(self) -> float:
        return self._state.velocity

    def _output_displacement(self) -> float:
        return self._state.displacement

    def _output_thrust(self) -> float:
        return thruster_thrust(self._params(), self._power_at(self._time))

    def _output_jet_velocity(self) -> float:
        return jet_velocity(self._power_at(self._time), self.tunnel_diameter, self.water_density)

    # FMI
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._time = float(start_time)

    def exit_initialization_mode(self):
        self._model = (self._params(), linear_ramp(self.thruster_power, self.power_ramp_time))

    def do_step(self, current_time, step_size):
        params, schedule = self._model
        power_at = (lambda _t: self.power) if self.use_power_input else schedule.power_at
        self._state = advance_sway(params, self._state, current_time, step_size, power_at, self.hydro_force)
        self._time = current_time + step_size
        return True

    def _get_fmu_state(self):
        return {"time": self._time, "state": tuple(self._state), "hydro_force": self.hydro_force,
                "power": self.power, "use_power_input": self.use_power_input}

    def _set_fmu_state(self, state):
        self._time = state["time"]
        self._state = SwayState(*state["state"])
        self.hydro_force = state["hydro_force"]
        self.power = state["power"]
        self.use_power_input = state["use_power_input"]

    def to_xml(self, model_options=dict()) -> Element:
        root = super().to_xml(model_options)
        units = Element("UnitDefinitions")
        for name in sorted({v.unit for v in self.vars.values() if isinstance(v, UnitReal)} - {"1"}):
            exponents = {base: str(power) for base, power in BASE_UNITS[name].items()}
            SubElement(SubElement(units, "Unit", name=name), "BaseUnit", exponents)
        root.insert(list(root).index(root.find("CoSimulation")) + 1, units)
        structure = root.find("ModelStructure")
        initial = SubElement(structure, "InitialUnknowns")
        for index, var in enumerate(self.vars.values(), start=1):
            if var.causality == Fmi2Causality.output:
                SubElement(initial, "Unknown", index=str(index))
        return root
