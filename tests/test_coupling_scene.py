"""Coupled scene loading: [coupling] settings, component tables and the component-type registry."""
from __future__ import annotations

import copy
import re

import numpy as np
import pytest

from coupling.component import Component, Port
from coupling.components import build_component, component_types, register_component_type
from coupling.cosim import cosim_from_dict, load_cosim, run_cosim
from sph_core.schema import SceneError

SOURCE = "quay.toml"
BASE = {
    "coupling": {"macro_step": 0.5, "end_time": 20.0},
    "components": {"ship": {"type": "ship"}, "fluid": {"type": "damping", "coefficient": 1.0e6}},
    "connections": ["ship.velocity -> fluid.velocity", "fluid.force -> ship.hydro_force"],
}


def with_changes(table: str, **changes) -> dict:
    data = copy.deepcopy(BASE)
    target = data
    for part in table.split("."):
        target = target[part]
    for key, value in changes.items():
        if value is None:
            del target[key]
        else:
            target[key] = value
    return data


def error_of(data) -> str:
    with pytest.raises(SceneError) as info:
        cosim_from_dict(data, SOURCE)
    assert "\n" not in str(info.value)
    return str(info.value)


def test_settings_are_read_with_their_defaults():
    cosim = cosim_from_dict(BASE, SOURCE)
    s = cosim.settings
    assert (s.macro_step, s.steps, s.order, s.inputs, s.sequence, s.start_time) == \
        (0.5, 40, "gauss-seidel", "hold", ("ship", "fluid"), 0.0)
    assert cosim.name == "quay" and cosim.end_time == 20.0


@pytest.mark.parametrize("table, changes, message", [
    ("coupling", {"order": "seidel"}, "quay.toml: coupling.order = 'seidel': must be one of ['gauss-seidel', 'jacobi']"),
    ("coupling", {"inputs": "linear"}, "quay.toml: coupling.inputs = 'linear': must be one of ['extrapolate', 'hold']"),
    ("coupling", {"macro_step": 0.0}, "quay.toml: coupling.macro_step = 0.0: must be > 0"),
    ("coupling", {"macro_step": None}, "quay.toml: coupling.macro_step: required key is missing"),
    ("coupling", {"end_time": 20.2},
     "quay.toml: coupling.end_time = 20.2: end_time - start_time must be a whole number of macro steps 0.5 s"),
    ("coupling", {"start_time": 30.0}, "quay.toml: coupling.end_time = 20.0: must exceed start_time = 30 s"),
    ("coupling", {"sequence": ["ship"]},
     "quay.toml: coupling.sequence = ['ship']: must name each component exactly once (components: ship, fluid)"),
    ("coupling", {"macrostep": 1.0}, "quay.toml: coupling.macrostep = 1.0: unknown key"),
    ("components.ship", {"type": "cfd"}, "quay.toml: components.ship.type = 'cfd': unknown component type (known: "),
    ("components.ship", {"drag_coef": 1.0}, "quay.toml: components.ship.drag_coef = 1.0: unknown key"),
    ("components.ship", {"ship_mass": "heavy"}, "quay.toml: components.ship.ship_mass = 'heavy': expected a number"),
    ("components.ship", {"ship_mass": -1.0},
     "quay.toml: components.ship.ship_mass = -1.0: must be positive"),
    ("components.fluid", {"coefficient": None}, "quay.toml: components.fluid.coefficient: required key is missing"),
    ("components.ship", {"type": "fmu", "path": "missing.fmu"},
     "quay.toml: components.ship.path = 'missing.fmu': FMU file missing.fmu: does not exist"),
    ("components", {"ship.a": {"type": "ship"}},
     "quay.toml: components.ship.a: component names must be non-empty and hold no '.'"),
    ("", {"scene": {}}, "quay.toml: scene = {}: unknown key"),
])
def test_scene_errors_name_file_key_and_value(table, changes, message):
    data = with_changes(table, **changes) if table else {**copy.deepcopy(BASE), **changes}
    assert error_of(data).startswith(message), error_of(data)


def test_fmu_errors_name_the_component_table_and_file(tmp_path):
    not_fmu = tmp_path / "ship.fmu"
    not_fmu.write_text("no zip")
    message = error_of(with_changes("components.ship", type="fmu", path=str(not_fmu)))
    assert re.search(r"^quay\.toml: components\.ship\.path = '.*ship\.fmu': FMU file .*ship\.fmu: is not an FMU", message), message


def test_scene_file_errors(tmp_path):
    with pytest.raises(SceneError, match="scene file not found"):
        load_cosim(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[coupling\n")
    with pytest.raises(SceneError, match=f"{re.escape(str(bad))}: not valid TOML"):
        load_cosim(bad)


class Recorder(Component):
    """A fluid stand-in registered the way the SPH component will be; ports <group>.<quantity>."""

    def __init__(self, name, groups):
        self.name, self.groups = name, groups

    def ports(self):
        return [Port(f"{g}.velocity", "m/s", "in", required=True) for g in self.groups] + \
               [Port(f"{g}.force", "N", "out") for g in self.groups]

    def initialise(self, t0):
        self.last = {f"{g}.velocity": 0.0 for g in self.groups}  # outputs are defined before any input

    def set_inputs(self, values):
        self.check_input_names(values)
        self.last = dict(values)

    def advance(self, t, dt):
        pass

    def get_outputs(self):
        return {f"{g}.force": -2.0 * self.last[f"{g}.velocity"] for g in self.groups}

    def save_state(self):
        return None

    def restore_state(self, state):
        pass


def make_recorder(name, table, base_dir):
    groups = table.raw("groups")
    return Recorder(name, groups)


def test_a_registered_type_is_built_from_its_table_with_unknown_keys_rejected():
    register_component_type("test_recorder", make_recorder, replace=True)
    assert "test_recorder" in component_types()
    data = {
        "coupling": {"macro_step": 1.0, "end_time": 3.0, "sequence": ["ship", "sph"]},
        "components": {"ship": {"type": "ship"}, "sph": {"type": "test_recorder", "groups": ["hull"]}},
        "connections": ["ship.velocity -> sph.hull.velocity", "sph.hull.force -> ship.hydro_force"],
    }
    series = run_cosim(cosim_from_dict(data, SOURCE))
    # Gauss-Seidel, ship first: the fluid reads the velocity at t + H and answers at t + H
    np.testing.assert_allclose(series["sph.hull.force->ship.hydro_force"],
                               -2.0 * series["ship.velocity->sph.hull.velocity"], rtol=1e-15)
    data["components"]["sph"]["resolution"] = 0.1
    assert error_of(data) == "quay.toml: components.sph.resolution = 0.1: unknown key (known here: groups, type)"


def test_registration_rules():
    with pytest.raises(ValueError, match="already registered"):
        register_component_type("ship", make_recorder)
    with pytest.raises(ValueError, match="must be callable or 'module:function'"):
        register_component_type("test_bad", "no_colon_here")
    register_component_type("test_by_path", "coupling.components:make_damping", replace=True)
    data = with_changes("components.fluid", type="test_by_path")
    assert type(cosim_from_dict(data, SOURCE).components["fluid"]).__name__ == "LinearDamping"


def test_paddle_drives_a_two_component_damping():
    data = {
        "coupling": {"macro_step": 0.1, "end_time": 2.0},
        "components": {
            "paddle": {"type": "paddle", "kind": "flap", "ramp_periods": 0.0,
                       "wave": {"depth": 3.0, "height": 0.2, "period": 4.0}},
            "fluid": {"type": "damping", "coefficient": 3.0, "size": 2},
        },
        "connections": ["paddle.velocity -> fluid.velocity"],
    }
    series = run_cosim(cosim_from_dict(data, SOURCE))
    assert series["paddle.velocity->fluid.velocity"].shape == (21, 2)


def test_paddle_table_errors():
    data = {"coupling": {"macro_step": 0.1, "end_time": 1.0},
            "components": {"paddle": {"type": "paddle", "kind": "flap", "wave": {"depth": 3.0, "height": 0.2}}}}
    assert error_of(data) == "quay.toml: components.paddle.wave: give period [s] or wavelength [m] (or both, with wins)"
    data["components"]["paddle"]["kind"] = "hinged"
    assert error_of(data).startswith("quay.toml: components.paddle.kind = 'hinged': must be one of ['flap', 'piston']")


def test_build_component_reads_the_type_first():
    from sph_core.schema import Table

    with pytest.raises(SceneError, match=r"quay.toml: components.x.type: required key is missing"):
        build_component("x", Table({}, SOURCE, "components.x"), base_dir=None)
