"""`--set KEY=VALUE` (sph_core.overrides): dotted paths into a scene, by name or index, into a
coupled scene's SPH scene with COMPONENT:PATH; a bad path is one line naming it."""
import json
from pathlib import Path

import pytest

from coupling.cli import main as kolk_main
from sph_core.overrides import apply, apply_all, parse_value, split_values
from sph_core.scene import load_scene
from sph_core.schema import UsageError, read_toml

ROOT = Path(__file__).resolve().parents[1]
DAMBREAK = ROOT / "scenes" / "dambreak_2d.toml"
UNBERTHING = ROOT / "scenes" / "unberthing_2d.toml"


def main(argv) -> int:
    return kolk_main([str(a) for a in argv])


def test_values_are_toml_and_lists_split_outside_brackets():
    assert [parse_value(v) for v in split_values('1e6, 2, true, [0.0, -1.0], "a,b", jacobi')] == [
        1e6, 2, True, [0.0, -1.0], "a,b", "jacobi"]
    with pytest.raises(UsageError, match="not a TOML value"):
        parse_value("[1, 2")


def test_paths_reach_tables_arrays_of_tables_by_name_or_index_and_array_elements():
    data = read_toml(DAMBREAK)
    out = apply(data, "blocks.column.max.1", 0.1)
    assert out["blocks"][0]["max"] == [0.05715, 0.1] and data["blocks"][0]["max"][1] == 0.1143  # a copy
    assert apply(data, "blocks.-1.material", "sand")["blocks"][1]["material"] == "sand"
    assert apply(data, "effects.xsph.eps", 0.3)["effects"]["xsph"]["eps"] == 0.3
    assert apply(data, "scene.skin", 0.1)["scene"]["skin"] == 0.1  # a key the file leaves out
    for path, says in (("blocks.pool.max", "no single entry named 'pool'"), ("blocks.7.max", "index 7 out of range"),
                       ("effects.nothing.x", "no table 'nothing'"), ("scene.dx.0", "float value, not a table")):
        with pytest.raises(UsageError, match=says):
            apply(data, path, 1.0, "scene.toml")


def test_component_paths_go_into_the_sph_components_set_table_and_change_its_scene():
    data = apply_all(read_toml(UNBERTHING), [("fluid:scene.dx", 0.8), ("fluid:blocks.bed.max.1", -0.4),
                                              ("components.ship.thruster_power", 4e6)])
    assert data["components"]["fluid"]["set"] == {"blocks.bed.max.1": -0.4}
    assert data["components"]["fluid"]["dx"] == 0.8  # the component's own dx, which its scene's would lose to
    assert data["components"]["ship"]["thruster_power"] == 4e6
    with pytest.raises(UsageError, match="is of type 'ship'"):
        apply_all(data, [("ship:scene.dx", 0.8)])
    with pytest.raises(UsageError, match="no component 'sea'"):
        apply_all(data, [("sea:scene.dx", 0.8)])
    assert load_scene(DAMBREAK, [("scene.dx", 0.004)]).dx == 0.004


def test_kolk_run_set_is_the_scene_with_that_value_and_a_resume_with_another_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", DAMBREAK, "--set", "scene.dx=0.006", "--steps", "5", "--out", out, "--quiet", "--json"]) == 0
    first = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    by_dx = tmp_path / "dx"
    assert main(["run", DAMBREAK, "--dx", "0.006", "--steps", "5", "--out", by_dx, "--quiet", "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["particles"] == first["particles"]
    assert main(["run", DAMBREAK, "--set", "scene.dx=0.006", "--set", "effects.xsph.eps=0.3", "--resume",
                 "--out", out, "--quiet"]) == 1
    assert "scene" in capsys.readouterr().err  # another scene's checkpoint: refused in one line
    with pytest.raises(SystemExit, match="2"):  # argparse's usage error
        main(["run", DAMBREAK, "--set", "scene.dx", "--out", out])
    assert "expected KEY=VALUE" in capsys.readouterr().err


def test_a_set_table_written_with_toml_dotted_keys_sets_those_paths():
    from coupling.cosim import check_cosim

    data = read_toml(UNBERTHING)
    data["components"]["fluid"]["set"] = {"effects": {"xsph": {"eps": 0.2}}, "scene.perturb": 1e-6}
    _, (scene,) = check_cosim(data, str(UNBERTHING), UNBERTHING.parent)
    assert scene.effects["xsph"]["eps"] == 0.2 and scene.perturb == 1e-6
    assert {"gravity", "viscosity", "soil"} <= set(scene.effects)  # the other effects kept


def test_overwrite_keeps_the_old_run_when_the_new_scene_fails_to_build(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", DAMBREAK, "--set", "scene.dx=0.006", "--steps", "5", "--out", out, "--quiet"]) == 0
    before = (out / "run.json").read_text()
    assert main(["run", DAMBREAK, "--set", "scene.dx=0.03", "--overwrite", "--out", out, "--quiet"]) == 1
    assert "outside the domain" in capsys.readouterr().err  # walls past the domain at this dx
    assert (out / "run.json").read_text() == before and (out / "checkpoint.h5").is_file()
