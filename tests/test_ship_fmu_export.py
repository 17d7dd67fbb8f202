"""The ship model exported as an FMI 2.0 FMU: valid, same code, same results as the native component."""
from __future__ import annotations

import argparse
import ast
import json
import math
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import ship_dynamics
from coupling.fmu_ship_component import FmuShip
from coupling.ship_component import ShipSway
from ship_dynamics import cli
from ship_dynamics.fmu_export import BUNDLE_PACKAGE, MODEL_MODULES, export_ship_fmu
from ship_dynamics.parameters import ShipParameters
from ship_dynamics.power import linear_ramp, power_table

SECTION_SCALE = 33.4  # 334 m ship, 10 m SPH section (seed sec. 4.1)
RAMP_TIME = 60.0  # s
PACKAGE_DIR = Path(ship_dynamics.__file__).resolve().parent


@pytest.fixture(scope="module")
def ship_fmu(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fmu") / "ship.fmu"
    return export_ship_fmu(path, ShipParameters(section_scale=SECTION_SCALE), power_ramp_time=RAMP_TIME)


def hull_force(t: float) -> float:
    """A made-up SPH section force [N]: a slow swell load plus a quay-wall cushion growing in time."""
    return -1.5e4 * math.sin(2 * math.pi * t / 47.0) - 20.0 * t


def drive(components, t_end: float, dt: float, inputs) -> list[list[dict]]:
    """Step components side by side with the same inputs; the outputs of each after every step."""
    history = [[] for _ in components]
    t = 0.0
    for c in components:
        c.initialise(0.0)
    while t < t_end - 1e-9:
        for c, h in zip(components, history):
            c.set_inputs(inputs(t))
            c.advance(t, dt)
            h.append(c.get_outputs())
        t += dt
    return history


def max_relative_difference(a: list[dict], b: list[dict]) -> float:
    """max over outputs of max_t |a - b| / max_t |b| (b is the reference)."""
    worst = 0.0
    for key in b[0]:
        scale = max(abs(row[key]) for row in b)
        worst = max(worst, max(abs(x[key] - y[key]) for x, y in zip(a, b)) / scale)
    return worst


def test_exported_fmu_passes_fmpy_validation(ship_fmu):
    assert validate_fmu(str(ship_fmu)) == []
    md = read_model_description(str(ship_fmu))
    assert md.fmiVersion == "2.0" and md.coSimulation is not None and md.modelExchange is None
    assert md.coSimulation.canGetAndSetFMUstate
    variables = {v.name: v for v in md.modelVariables}
    expected = {
        "ship_mass": ("parameter", "kg", 1e8),
        "added_mass": ("parameter", "kg", 1e8),
        "lateral_area": ("parameter", "m2", 4000.0),
        "drag_coefficient": ("parameter", None, 1.0),
        "thruster_power": ("parameter", "W", 2.5e6),
        "power_ramp_time": ("parameter", "s", RAMP_TIME),
        "tunnel_diameter": ("parameter", "m", 3.0),
        "water_density": ("parameter", "kg/m3", 1025.0),
        "section_scale": ("parameter", None, SECTION_SCALE),
        "hydro_force": ("input", "N", 0.0),
        "power": ("input", "W", 0.0),
        "velocity": ("output", "m/s", None),
        "displacement": ("output", "m", None),
        "thrust": ("output", "N", None),
        "jet_velocity": ("output", "m/s", None),
    }
    for name, (causality, unit, start) in expected.items():
        v = variables[name]
        assert (v.causality, v.unit) == (causality, unit), name
        assert (None if v.start is None else float(v.start)) == start, name
    assert variables["use_power_input"].type == "Boolean" and variables["use_power_input"].causality == "input"


def test_fmu_bundles_the_native_model_code_unchanged(ship_fmu):
    with zipfile.ZipFile(ship_fmu) as archive:
        for module in MODEL_MODULES:
            bundled = archive.read(f"resources/{BUNDLE_PACKAGE}/{module}")
            assert bundled == (PACKAGE_DIR / module).read_bytes(), module
        slave = archive.read("resources/kolk_ship_sway.py")
    assert slave == (PACKAGE_DIR / "fmu_slave.py").read_bytes()
    # the bundle must run without kolk: standard library and relative imports only
    allowed = {"__future__", "bisect", "dataclasses", "math", "typing"}
    for module in MODEL_MODULES:
        tree = ast.parse((PACKAGE_DIR / module).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                assert {a.name.split(".")[0] for a in node.names} <= allowed, module
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                assert node.module.split(".")[0] in allowed, (module, node.module)


def test_native_and_fmu_agree_over_a_600_s_manoeuvre_with_ramp_and_hull_force(ship_fmu):
    def native_ship() -> ShipSway:
        return ShipSway(ShipParameters(section_scale=SECTION_SCALE), linear_ramp(2.5e6, RAMP_TIME))

    fmu = FmuShip(ship_fmu)  # section scale and ramp are the export's start values
    try:
        a, b = drive([fmu, native_ship()], 600.0, 0.5, lambda t: {"hydro_force": hull_force(t)})
    finally:
        fmu.finalise()
    assert max_relative_difference(a, b) < 1e-6
    # the hull force matters: without it the ship ends elsewhere
    (calm,) = drive([native_ship()], 600.0, 0.5, lambda t: {})
    assert abs(calm[-1]["displacement"] - b[-1]["displacement"]) > 0.05 * abs(calm[-1]["displacement"])
    assert b[-1]["thrust"] == pytest.approx(5.658e5, rel=1e-3)


def test_native_and_fmu_agree_with_power_through_the_input_port(ship_fmu):
    table = power_table([0.0, 100.0, 300.0, 400.0, 600.0], [0.0, 2.5e6, 2.5e6, 0.5e6, 0.0])

    def inputs(t):
        return {"hydro_force": hull_force(t), "power": table.power_at(t)}

    native = ShipSway(ShipParameters(section_scale=SECTION_SCALE))
    fmu = FmuShip(ship_fmu, parameters={"thruster_power": 1.0e6})  # ignored once the power port is fed
    try:
        a, b = drive([fmu, native], 600.0, 1.0, inputs)
    finally:
        fmu.finalise()
    assert max_relative_difference(a, b) < 1e-6
    # the power input is held over each step: after the step from 350 s the thrust is that of P(350 s)
    assert b[350]["thrust"] == pytest.approx(ship_dynamics.thruster_thrust(native.params, table.power_at(350.0)))


def test_fmu_parameters_set_at_import_override_export_start_values(ship_fmu):
    params = ShipParameters(ship_mass=5e7, added_mass=7e7, water_density=1000.0, tunnel_diameter=2.5,
                            drag_coefficient=1.2, lateral_area=3000.0, section_scale=2.0)
    overrides = {name: getattr(params, name) for name in
                 ("ship_mass", "added_mass", "water_density", "tunnel_diameter", "drag_coefficient",
                  "lateral_area", "section_scale")}
    native = ShipSway(params, linear_ramp(1.5e6, 0.0))
    fmu = FmuShip(ship_fmu, parameters={**overrides, "thruster_power": 1.5e6, "power_ramp_time": 0.0})
    try:
        a, b = drive([fmu, native], 300.0, 2.0, lambda t: {"hydro_force": hull_force(t)})
    finally:
        fmu.finalise()
    assert max_relative_difference(a, b) < 1e-6


def test_fmu_state_save_restore_allows_an_exact_retry(ship_fmu):
    fmu = FmuShip(ship_fmu)
    fmu.initialise(0.0)
    try:
        t = 0.0
        for _ in range(20):
            fmu.set_inputs({"hydro_force": hull_force(t)})
            fmu.advance(t, 1.0)
            t += 1.0
        saved = fmu.save_state()
        fmu.set_inputs({"hydro_force": 4e4})
        fmu.advance(t, 5.0)
        first = fmu.get_outputs()
        fmu.restore_state(saved)
        assert fmu.time == t
        fmu.set_inputs({"hydro_force": -4e4, "power": 0.0})  # a rejected try, with the power port fed
        fmu.advance(t, 5.0)
        assert fmu.get_outputs()["velocity"] < first["velocity"] and fmu.get_outputs()["thrust"] == 0.0
        fmu.restore_state(saved)
        fmu.set_inputs({"hydro_force": 4e4})
        fmu.advance(t, 5.0)
        assert fmu.get_outputs() == first
    finally:
        fmu.finalise()


# kolk fmu export / info


def kolk(*argv: str) -> int:
    parser = argparse.ArgumentParser(prog="kolk")
    cli.register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(list(argv))
    return args.handler(args)


def test_cli_export_then_info(tmp_path, capsys):
    out = tmp_path / "ship.fmu"
    settings = ["--set", "water_density=1000", "--set", "section_scale=33.4"]
    assert kolk("fmu", "export", "ship", "-o", str(out), *settings) == 0
    assert validate_fmu(str(out)) == []
    capsys.readouterr()
    assert kolk("fmu", "info", str(out), "--json") == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert info["fmiVersion"] == "2.0" and info["coSimulation"]["canGetAndSetFMUstate"] is True
    assert "linux64" in info["platforms"]
    variables = {v["name"]: v for v in info["variables"]}
    assert float(variables["water_density"]["start"]) == 1000.0
    assert variables["velocity"]["causality"] == "output" and variables["velocity"]["unit"] == "m/s"

    assert kolk("fmu", "info", str(out)) == 0
    table = capsys.readouterr().out
    assert "canGetAndSetFMUstate" in table
    header = next(line for line in table.splitlines() if line.startswith("name"))
    assert header.split() == ["name", "causality", "variability", "type", "unit", "start"]
    row = next(line for line in table.splitlines() if line.startswith("water_density "))
    assert row.split() == ["water_density", "parameter", "fixed", "Real", "kg/m3", "1000"]


def test_cli_errors_give_exit_codes_and_messages(tmp_path, capsys):
    assert kolk("fmu", "info", str(tmp_path / "missing.fmu")) == 1
    assert "missing.fmu: does not exist" in capsys.readouterr().err
    assert kolk("fmu", "export", "ship", "-o", str(tmp_path / "x.fmu"), "--set", "hull_colour=3") == 2
    assert "unknown parameter(s) ['hull_colour']" in capsys.readouterr().err
    assert kolk("fmu", "export", "ship", "-o", str(tmp_path / "x.fmu"), "--set", "ship_mass=-1") == 2
    assert "ship_mass must be positive" in capsys.readouterr().err
    assert not (tmp_path / "x.fmu").exists()
