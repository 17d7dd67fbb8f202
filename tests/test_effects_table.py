"""The effect table (sph_core.effects): one declaration per effect, read by scene loading, the
solver's set-up, `kolk effects` and the scene reference."""
import json
from pathlib import Path

import numpy as np
import pytest

from sph_core.effects import BY_NAME, FIELDS, NEEDS, TABLE, ParticleFields, active_fields, effect_records, markdown
from sph_core.physics.declare import SetUp
from sph_core.physics.eos.tait import tait_for
from sph_core.scene import scene_from_dict
from sph_core.schema import SceneError

ROOT = Path(__file__).resolve().parents[1]


def box(effects: dict, dim: int = 2) -> dict:
    """Water and sand side by side in a tank, small enough to step in a moment."""
    return {
        "scene": {"name": "table", "dim": dim, "dx": 0.05, "end_time": 0.1},
        "domain": {"min": [-0.2] * dim, "max": [1.2] * dim},
        "sound": {"v_max": 1.0},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3},
                      {"name": "sand", "rho0": 1600.0, "viscosity": 1e-3, "friction_angle": 30.0}],
        "blocks": [{"name": "w", "kind": "box", "material": "water", "min": [0.0] * dim, "max": [0.5] + [0.4] * (dim - 1)},
                   {"name": "s", "kind": "box", "material": "sand", "min": [0.5] + [0.0] * (dim - 1),
                    "max": [1.0] + [0.4] * (dim - 1)},
                   {"name": "t", "kind": "tank", "material": "water", "wall": "tank", "min": [0.0] * dim,
                    "max": [1.0] * dim}],
        "effects": effects,
    }


def with_needs(name: str) -> dict:
    effects = {name: {}}
    for other in NEEDS.get(name, ()):
        effects.update(with_needs(other))
    if name == "damping":
        effects[name] = {"start": [0.6, 0.0], "end": [1.0, 0.0]}
    return effects


def test_the_scene_reference_lists_the_table():
    text = (ROOT / "docs" / "scenes.md").read_text()
    start, end = "<!-- effects-table:start -->\n", "\n<!-- effects-table:end -->"
    assert text[text.index(start) + len(start):text.index(end)] == markdown(), \
        "docs/scenes.md: regenerate the effects table with `kolk effects --markdown`"


@pytest.mark.parametrize("name", [e.name for e in TABLE])
def test_each_effect_loads_with_its_declared_defaults_and_owns_only_its_arrays(name):
    scene = scene_from_dict(box(with_needs(name)), "table.toml")
    effect = BY_NAME[name]
    chosen = next((p.default for p in effect.params if p.name == effect.variant_key), None)  # the default variant's keys
    defaults = {p.name: p.default for p in effect.params if not callable(p.default) and p.name not in ("start", "end")
                and (not p.variants or chosen in p.variants)}
    assert {k: v for k, v in scene.effects[name].items() if k in defaults} == defaults
    eos = tait_for([1000.0, 1600.0], 1.0)
    records = effect_records(scene, SetUp(scene, 2.4 * scene.dx, eos, 1.0, (0.0, -9.81, 0.0)))
    assert getattr(records, name) is not None
    assert all(getattr(records, e.name) is None for e in TABLE if e.name not in scene.effects)
    fields = ParticleFields(active_fields(scene, False, False), 7)
    own = {f.name for e in TABLE if e.name in scene.effects for f in e.fields}
    for f in FIELDS:
        a = fields.arrays[f.name]
        assert a.shape[0] == (7 if f.name in own or f.name in ("acc", "drho", "p", "p_rho2") else 0), f.name


def test_an_unknown_effect_is_refused_naming_the_known_ones():
    with pytest.raises(SceneError, match=r"effects\.vorticity = \{\}: unknown effect \(known: damping, "):
        scene_from_dict(box({"vorticity": {}}), "table.toml")


def test_an_effect_without_what_it_needs_is_refused():
    with pytest.raises(SceneError, match=r"effects\.suspension: needs \[effects\.soil\]"):
        scene_from_dict(box({"viscosity": {}, "suspension": {}}), "table.toml")


def test_kolk_effects_json_lists_every_effect(capsys):
    from coupling.cli import main

    assert main(["effects", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert list(listed) == [e.name for e in TABLE]
    assert listed["suspension"]["needs"] == ["viscosity", "soil"]
    assert listed["xsph"]["params"]["eps"]["default"] == "0.1"
    assert np.isclose(float(listed["shifting"]["params"]["coefficient"]["default"]), 2.0)
