"""A ship component backed by an FMI 2.0 or 3.0 co-simulation FMU (the layer above ship_dynamics.fmi).

A mapping table {port name: FMU variable name} plugs in FMUs whose variables are named otherwise;
the component offers only the ports the table names (see coupling.ship_component.SHIP_PORTS).
The FMU is checked when the component is made, value references are resolved once, and the
component steps the FMU explicitly: set inputs, doStep(t, dt), get outputs. What the FMU does
wrong raises ship_dynamics.errors.FmuError (FmuCheckError, FmuStepError), misuse ComponentError;
coupling.components makes either a scene error when the component is built from a scene.
"""
from __future__ import annotations

import math
import shutil
import tempfile
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import fmpy
import numpy as np

from coupling.component import Component, ComponentError, Port, Value
from coupling.ship_component import SHIP_PORTS, finite_input
from ship_dynamics.errors import FmuError, FmuStepError
from ship_dynamics.fmi import FmiCallError, FmiSlave, log_suffix, status_name
from ship_dynamics.fmu_check import REAL_TYPES, ExpectedVariable, check_fmu

SHIP_FMU_MAPPING = {port.name: port.name for port in SHIP_PORTS}
"""Mapping for FMUs exported by ship_dynamics.fmu_export: the variables bear the port names."""
POWER_SWITCH = "use_power_input"  # Boolean FMU input set true once the power port is fed
_CAUSALITY = {"in": "input", "out": "output"}  # FMU causality a port direction needs


@dataclass
class FmuSavedState:
    """A snapshot from save_state: the FMU state handle plus the component's own bookkeeping."""

    time: float
    handle: Any
    power_fed: bool
    instance: FmiSlave  # the FMU instance the handle belongs to


class FmuShip(Component):
    """Ship sway from an FMU, through the same ports as the native ShipSway."""

    def __init__(
        self,
        fmu_path: str | Path,
        mapping: Mapping[str, str] | None = None,
        parameters: Mapping[str, float | int | bool] | None = None,
        power_switch: str | None = POWER_SWITCH,
        name: str = "ship_fmu",
    ) -> None:
        self.path = Path(fmu_path)
        self.name = name
        self.mapping = dict(SHIP_FMU_MAPPING if mapping is None else mapping)
        ports = {p.name: p for p in SHIP_PORTS}
        unknown = sorted(set(self.mapping) - set(ports))
        if unknown:
            raise ComponentError(
                f"component {name!r}: mapping names unknown port(s) {unknown}; ports are {sorted(ports)}"
            )
        self._ports = [p for p in SHIP_PORTS if p.name in self.mapping]
        self.parameters = dict(parameters or {})
        self.power_switch = power_switch if "power" in self.mapping else None

        expected = [
            ExpectedVariable(
                var, f"port {port!r}", (_CAUSALITY[ports[port].direction],), tuple(REAL_TYPES), ports[port].unit
            )
            for port, var in self.mapping.items()
        ]
        expected += [
            ExpectedVariable(var, "a parameter", ("parameter", "structuralParameter")) for var in self.parameters
        ]
        if self.power_switch is not None:
            expected.append(ExpectedVariable(self.power_switch, "the power switch", ("input",), ("Boolean",)))
        self.model_description = check_fmu(self.path, expected)

        variables = {v.name: v for v in self.model_description.modelVariables}
        self._vr = {port: variables[var].valueReference for port, var in self.mapping.items()}
        self._outputs = [p.name for p in self._ports if p.direction == "out"]
        self._output_vrs = [self._vr[port] for port in self._outputs]
        self._parameter_vars = [(variables[n], value) for n, value in self.parameters.items()]
        self._switch_vr = variables[self.power_switch].valueReference if self.power_switch else None
        self.can_save_state = bool(self.model_description.coSimulation.canGetAndSetFMUstate)
        self.can_serialize = self.can_save_state and bool(self.model_description.coSimulation.canSerializeFMUstate)

        self._slave: FmiSlave | None = None
        self._unzip_dir: str | None = None
        self._time = 0.0
        self._power_fed = False
        self._unused_states: list[Any] = []  # handles of dropped snapshots, freed at the next save or finalise

    @property
    def time(self) -> float:
        """Current time [s]."""
        return self._time

    def ports(self) -> list[Port]:
        return list(self._ports)

    def _fail(self, what: str, error: FmiCallError) -> FmuError:
        return FmuError(f"component {self.name!r}, FMU file {self.path}: {what} failed: {error}")

    def initialise(self, t0: float) -> None:
        if not math.isfinite(t0):
            raise ComponentError(f"component {self.name!r}: start time must be finite, got {t0!r}")
        self.finalise()
        self._unused_states = []  # a new list: snapshots of an earlier instance never reach this one
        self._unzip_dir = tempfile.mkdtemp(prefix="kolk_fmu_")
        fmpy.extract(str(self.path), unzipdir=self._unzip_dir)
        try:
            self._slave = FmiSlave(self._unzip_dir, self.model_description, self.name)
        except OSError as e:  # the platform binary is there but does not load
            raise FmuError(f"component {self.name!r}, FMU file {self.path}: its binary does not load: {e}") from None
        try:
            self._slave.instantiate()
            for var, value in self._parameter_vars:
                if var.type in REAL_TYPES:
                    self._slave.set_real([var.valueReference], [value])
                elif var.type == "Boolean":
                    self._slave.set_boolean([var.valueReference], [value])
                else:
                    self._slave.set_integer([var.valueReference], [value])
            self._slave.enter_initialization(float(t0))
            self._slave.exit_initialization()
        except FmiCallError as e:
            raise self._fail("initialisation", e) from None
        self._time = float(t0)
        self._power_fed = False

    def _running(self) -> FmiSlave:
        if self._slave is None:
            raise ComponentError(f"component {self.name!r}: not initialised")
        return self._slave

    def set_inputs(self, values: Mapping[str, Value]) -> None:
        self.check_input_names(values)
        slave = self._running()
        vrs, numbers = [], []
        for port, value in values.items():
            vrs.append(self._vr[port])
            numbers.append(finite_input(self.name, port, value))
        try:
            slave.set_real(vrs, numbers)
            if "power" in values and not self._power_fed and self._switch_vr is not None:
                slave.set_boolean([self._switch_vr], [True])
        except FmiCallError as e:
            raise self._fail("setting inputs", e) from None
        self._power_fed = self._power_fed or "power" in values

    def advance(self, t: float, dt: float) -> None:
        slave = self._running()
        if not (math.isfinite(t) and math.isfinite(dt) and dt > 0.0):
            raise ComponentError(f"component {self.name!r}: bad step t = {t!r}, dt = {dt!r}")
        self.check_advance_time(t)
        try:
            terminate = slave.do_step(t, dt)
        except FmiCallError as e:
            raise FmuStepError(
                f"component {self.name!r}, FMU file {self.path}: doStep from t = {t:g} s over {dt:g} s "
                f"returned status {status_name(e.status)}{log_suffix(e.log)}",
                e.status,
                t,
            ) from None
        if terminate:
            raise FmuError(f"component {self.name!r}, FMU file {self.path}: asked to terminate at t = {t + dt:g} s")
        self._time = t + dt

    def get_outputs(self) -> dict[str, Value]:
        try:
            values = self._running().get_real(self._output_vrs)
        except FmiCallError as e:
            raise self._fail("reading outputs", e) from None
        return dict(zip(self._outputs, values))

    def save_state(self) -> FmuSavedState:
        slave = self._running()
        if not self.can_save_state:
            raise FmuError(f"component {self.name!r}, FMU file {self.path}: the FMU cannot get and set its state")
        try:
            self._free_unused_states(slave)
            handle = slave.get_state()
        except FmiCallError as e:
            raise self._fail("getting the FMU state", e) from None
        saved = FmuSavedState(self._time, handle, self._power_fed, slave)
        # when the master drops the snapshot, free its handle later, outside any FMI call
        weakref.finalize(saved, self._unused_states.append, handle)
        return saved

    def _free_unused_states(self, slave: FmiSlave) -> None:
        while self._unused_states:
            slave.free_state(self._unused_states.pop())

    def restore_state(self, state: FmuSavedState) -> None:
        slave = self._running()
        if not isinstance(state, FmuSavedState) or state.instance is not slave:
            raise ComponentError(f"component {self.name!r}: restore_state needs a snapshot of this run's FMU instance")
        try:
            slave.set_state(state.handle)
        except FmiCallError as e:
            raise self._fail("setting the FMU state", e) from None
        self._time, self._power_fed = state.time, state.power_fed

    def checkpoint_problem(self) -> str | None:
        if self.can_serialize:
            return None
        return (f"component {self.name!r}, FMU file {self.path}: the FMU cannot serialize its state "
                "(canSerializeFMUstate is not true), so the run cannot be resumed from a checkpoint; "
                "export it with state serialization (`kolk fmu export` does) or run it through in one go")

    def checkpoint(self) -> dict:
        """The FMU's state serialized by FMI (fmi2SerializeFMUstate / fmi3SerializeFMUState)."""
        problem = self.checkpoint_problem()
        if problem:
            raise ComponentError(problem)
        saved = self.save_state()
        try:
            data = saved.instance.serialize_state(saved.handle)
        except FmiCallError as e:
            raise self._fail("serializing the FMU state", e) from None
        return {"fmu_state": np.frombuffer(data, dtype=np.uint8), "time": self._time,
                "power_fed": int(self._power_fed)}

    def resume(self, state: dict, start_time: float) -> None:
        self.initialise(start_time)
        slave = self._running()
        try:
            handle = slave.deserialize_state(np.asarray(state["fmu_state"], dtype=np.uint8).tobytes())
            slave.set_state(handle)
            slave.free_state(handle)
        except FmiCallError as e:
            raise self._fail("restoring the serialized FMU state", e) from None
        self._time, self._power_fed = float(state["time"]), bool(state["power_fed"])

    def finalise(self) -> None:
        slave, self._slave = self._slave, None
        if slave is not None:
            try:
                self._free_unused_states(slave)
                slave.terminate()
            except FmiCallError:
                pass  # an FMU that failed a step may refuse to terminate; it is freed all the same
            slave.free()
        if self._unzip_dir is not None:
            shutil.rmtree(self._unzip_dir, ignore_errors=True)
            self._unzip_dir = None
