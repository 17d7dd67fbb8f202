"""Components made from a scene's [components.<name>] tables, by their `type`.

A factory is factory(name, table, base_dir) -> Component: `name` is the table's name, `table` a
sph_core.schema.Table of [components.<name>] (its `type` already read; the factory reads its
other keys, and calls done() on any sub-table it opens; unknown keys of the table itself are
rejected here afterwards), base_dir the scene file's folder, against which relative paths resolve.

Built-in types: ship (native sway model, seed sec. 4.1), fmu (an FMU-backed ship), paddle (wave
paddle, seed sec. 4.2), damping (linear damping stand-in for the fluid) and sph (the SPH solver,
coupling.sph_component). Each factory imports its model's package when it is called, so a scene
imports only the packages of the types it names.
"""
from __future__ import annotations

import dataclasses
import importlib
import warnings
from pathlib import Path
from typing import Callable

from coupling.component import Component, ComponentError
from sph_core.schema import SceneError, Table

ComponentFactory = Callable[[str, Table, Path], Component]

# Ranges of the paddle's and the damping's keys (low, high, unit, why); the ship's are
# ship_dynamics.parameters.RANGES, the wave's waves.spec.RANGES (docs/coupling.md).
RAMP_PERIODS_RANGE = (0.0, 100.0, "", "wave periods; paddles ramp up over 1 to 5")
DAMPING_RANGE = (0.0, 1.0e12, "N s/m", "stops a 1e10 kg ship within 0.01 s")


def _one_line(error: Exception) -> str:
    return " ".join(str(error).split("\n"))


def make_ship(name: str, table: Table, base_dir: Path) -> Component:
    """Native ship (coupling.ship_component). Keys: the ShipParameters fields (defaults there),
    thruster_power [W] and power_ramp_time [s] (linear ramp from 0 W at t = 0; 0 for constant)."""
    from coupling.ship_component import ShipSway
    from ship_dynamics.parameters import ShipParameters, parameter_problem
    from ship_dynamics.power import RATED_POWER, linear_ramp

    defaults = {f.name: getattr(ShipParameters(), f.name) for f in dataclasses.fields(ShipParameters)}
    defaults.update(thruster_power=RATED_POWER, power_ramp_time=0.0)
    values = {}
    for key, default in defaults.items():
        values[key] = table.number(key, default)
        problem = parameter_problem(key, values[key])  # the range of ship_dynamics.parameters.RANGES
        if problem is not None:
            raise table.fail(key, table.raw(key, values[key]), problem)
    power, ramp_time = values.pop("thruster_power"), values.pop("power_ramp_time")
    try:
        params = ShipParameters(**values)
    except ValueError as e:
        raise SceneError(f"{table.source}: {table.path}: {_one_line(e)}") from None
    return ShipSway(params, linear_ramp(power, ramp_time), name=name)


def make_fmu(name: str, table: Table, base_dir: Path) -> Component:
    """FMU-backed ship (coupling.fmu_ship_component). Keys: path (.fmu, relative to the scene file),
    [variables] {port: FMU variable} (default: the names of kolk's exported ship FMU),
    [parameters] {FMU parameter: start value, of the variable's type; kolk's ship FMU takes the
    values the native ship does}, power_switch (Boolean input; "" for none)."""
    from coupling.fmu_ship_component import POWER_SWITCH, SHIP_FMU_MAPPING, FmuShip
    from ship_dynamics.errors import FmuError
    from ship_dynamics.fmu_check import open_model_description

    path = Path(table.string("path"))
    path = path if path.is_absolute() else base_dir / path
    mapping = dict(SHIP_FMU_MAPPING)
    variables = table.table("variables", None)
    if variables is not None:
        mapping = {port: variables.string(port) for port in list(variables.data)}
        variables.done()
    given = table.table("parameters", None)
    switch = table.string("power_switch", POWER_SWITCH) or None
    try:
        parameters = {} if given is None else _fmu_parameters(given, open_model_description(path))
        return FmuShip(path, mapping, parameters, switch, name=name)
    except (ComponentError, FmuError) as e:  # a misfit FMU (FmuCheckError) is a scene error too
        raise table.fail("path", str(path), _one_line(e)) from None


_FMU_INTEGERS = ("Integer", "Enumeration", "Int32")  # FMI types FmuShip sets as 32-bit integers


def _fmu_parameters(given: Table, md) -> dict:
    """The [parameters] table, each value read as its FMU variable's type, and for kolk's own ship
    FMU checked as the native ship checks it."""
    from ship_dynamics.fmu_export import MODEL_IDENTIFIER

    variables = {v.name: v for v in md.modelVariables}
    settable = sorted(n for n, v in variables.items() if v.causality in ("parameter", "structuralParameter"))
    kolk = md.coSimulation is not None and md.coSimulation.modelIdentifier == MODEL_IDENTIFIER
    out = {}
    for key in list(given.data):
        var = variables.get(key)
        if var is None or var.name not in settable:
            why = ("the FMU has no such variable" if var is None
                   else f"the FMU's {key} is of causality {var.causality!r}")
            raise given.fail(key, given.raw(key), f"{why}, not a parameter (its parameters: {', '.join(settable)})")
        out[key] = _fmu_value(given, key, var.type)
        if kolk:
            _check_ship_value(given, key, out[key])
    given.done()
    return out


def _fmu_value(given: Table, key: str, fmi_type: str) -> float | int | bool:
    from ship_dynamics.fmu_check import REAL_TYPES

    try:
        if fmi_type in REAL_TYPES:
            return given.number(key)
        if fmi_type == "Boolean":
            return given.boolean(key)
        if fmi_type in _FMU_INTEGERS:
            return given.integer(key, min=-2 ** 31, max=2 ** 31 - 1)
    except SceneError as e:
        raise SceneError(f"{e} (the FMU's {key} is {fmi_type})") from None
    raise given.fail(key, given.raw(key), f"the FMU's {key} is of type {fmi_type}, which a scene cannot set")


def _check_ship_value(given: Table, key: str, value) -> None:
    """A value for kolk's ship FMU: what the native ship accepts (ship_dynamics.parameters.RANGES:
    the ShipParameters fields and the power schedule's thruster_power, power_ramp_time)."""
    from ship_dynamics.parameters import RANGES, parameter_problem

    problem = parameter_problem(key, value) if key in RANGES else None
    if problem is not None:
        raise given.fail(key, given.data[key], f"{problem} (a parameter of kolk's ship model)")


def make_paddle(name: str, table: Table, base_dir: Path) -> Component:
    """Wave paddle (coupling.paddle_component). Keys: kind ("flap" or "piston"), [wave] (waves.spec
    keys: depth, height, period and/or wavelength, wins), pivot [x, z] [m], ramp_periods, phase
    [rad], second_order (piston only: Madsen's 2 omega correction)."""
    from coupling.paddle_component import PaddleComponent
    from waves.paddle import DEFAULT_RAMP_PERIODS, flap_motion, piston_motion
    from waves.spec import RANGES, RegularWave

    kind = table.string("kind", choices=("flap", "piston"))
    wave_table = table.table("wave")
    for key, (low, high, unit, why) in RANGES.items():  # named as scene keys; from_table checks them again
        wave_table.number(key, None, positive=True, min=low, max=high, unit=unit, why=why)
    try:
        wave = RegularWave.from_table(wave_table.data, source=f"{table.source}: {wave_table.path}")
    except ValueError as e:
        raise SceneError(_one_line(e)) from None
    wave_table.used.update(wave_table.data)  # from_table rejects unknown keys itself
    if wave.warning:
        warnings.warn(wave.warning, stacklevel=2)
    options = dict(pivot=table.vector("pivot", 2, [0.0, 0.0]),
                   ramp_periods=table.number("ramp_periods", DEFAULT_RAMP_PERIODS, min=RAMP_PERIODS_RANGE[0],
                                             max=RAMP_PERIODS_RANGE[1], why=RAMP_PERIODS_RANGE[3]),
                   phase=table.number("phase", 0.0))
    if kind == "flap":
        motion = flap_motion(wave, **options)
    else:
        second_order = table.boolean("second_order", False)
        try:
            motion = piston_motion(wave, second_order=second_order, **options)
        except ValueError as e:
            raise table.fail("second_order", second_order, _one_line(e)) from None
    return PaddleComponent(motion, name=name, wave=wave)


def make_damping(name: str, table: Table, base_dir: Path) -> Component:
    """Linear damping stand-in for the fluid (coupling.damping). Keys: coefficient c [N s/m], size."""
    from coupling.damping import LinearDamping

    low, high, unit, why = DAMPING_RANGE
    return LinearDamping(table.number("coefficient", min=low, max=high, unit=unit, why=why),
                         table.integer("size", 1, min=1), name=name)


_FACTORIES: dict[str, ComponentFactory | str] = {
    "ship": make_ship,
    "fmu": make_fmu,
    "paddle": make_paddle,
    "damping": make_damping,
    "sph": "coupling.sph_component:make_sph",
}


def register_component_type(type_name: str, factory: ComponentFactory | str, *, replace: bool = False) -> None:
    """Let scenes use `type = type_name`. factory: a callable, or "module:function", imported on first use."""
    if not isinstance(type_name, str) or not type_name:
        raise ValueError(f"a component type name must be a non-empty string, got {type_name!r}")
    if type_name in _FACTORIES and not replace:
        raise ValueError(f"component type {type_name!r} is already registered (pass replace=True to replace it)")
    if not (callable(factory) or (isinstance(factory, str) and factory.count(":") == 1)):
        raise ValueError(f"factory for {type_name!r} must be callable or 'module:function', got {factory!r}")
    _FACTORIES[type_name] = factory


def component_types() -> list[str]:
    """The type names a scene may use."""
    return sorted(_FACTORIES)


def _factory(type_name: str) -> ComponentFactory:
    factory = _FACTORIES[type_name]
    if isinstance(factory, str):
        module, _, attr = factory.partition(":")
        factory = getattr(importlib.import_module(module), attr)
        _FACTORIES[type_name] = factory
    return factory


def build_component(name: str, table: Table, base_dir: Path) -> Component:
    """Make the component [components.<name>] describes; errors are one-line SceneErrors."""
    if "." in name or not name:
        raise SceneError(f"{table.source}: {table.path}: component names must be non-empty and hold no '.'")
    type_name = table.string("type")
    if type_name not in _FACTORIES:
        raise table.fail("type", type_name, f"unknown component type (known: {', '.join(component_types())})")
    from sph_core.distributed import world

    def build() -> Component:
        try:
            component = _factory(type_name)(name, table, base_dir)
        except SceneError:
            raise
        except ComponentError as e:
            raise SceneError(f"{table.source}: {table.path}: {_one_line(e)}") from None
        table.done()
        return component

    comm = world()
    if comm is None or type_name == "sph":  # an SPH component shares its particles over the ranks
        return build()
    from coupling.rank_zero import OnRankZero

    return OnRankZero(comm, name, build)
