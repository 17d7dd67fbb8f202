"""Bad inputs (issue #27): a damaged scene file, data file, FMU or run output gives one line of
the project's own error naming the file and the key or value, before any work. No run here."""
from __future__ import annotations

import copy
import json
import zipfile
from pathlib import Path

import h5py
import numpy as np
import pytest

from coupling.cosim import cosim_from_dict
from coupling.report import report
from coupling.report.bed import read_snapshot
from coupling.report.series import read_run
from ship_dynamics.errors import FmuCheckError
from ship_dynamics.fmu_check import check_fmu
from sph_core.h5read import open_h5
from sph_core.particles import build_particles
from sph_core.scene import load_scene, scene_from_dict
from sph_core.schema import SceneError, read_toml

SCENE = {
    "scene": {"name": "t", "dim": 2, "dx": 0.05, "end_time": 0.1},
    "domain": {"min": [-0.2, -0.2], "max": [1.2, 1.4]},
    "materials": [{"name": "water", "rho0": 1000.0}],
    "blocks": [{"kind": "box", "material": "water", "min": [0, 0], "max": [1, 1]},
               {"kind": "tank", "material": "water", "wall": "tank", "min": [0, 0], "max": [1, 1.2]}],
}
SCENE_TOML = """[scene]
name = "t"
dim = 2
dx = 0.05
end_time = 0.1
"""


def one_line(err, *fragments) -> str:
    msg = str(err.value)
    assert "\n" not in msg, msg
    for f in fragments:
        assert f in msg, f"{f!r} not in {msg!r}"
    return msg


def scene_with(table: str, entry: dict) -> dict:
    d = copy.deepcopy(SCENE)
    d.setdefault(table, []).append(entry)
    return d


# --- 1. a scene file that is not UTF-8 text ------------------------------------------------

@pytest.mark.parametrize("raw, fragments", [
    (SCENE_TOML.encode() + b'description = "caf\xe9"\n', ["not UTF-8 text", "byte 0xe9", "offset 70", "line 6"]),
    (b"\x89HDF\r\n\x1a\n\0\0\0\0" + bytes(range(256)), ["a binary file, not a TOML scene", "offset 8"]),
    ("[scene]\n".encode("utf-16"), ["UTF-16 text, not a TOML scene"]),
    (b"a = " + b"[" * 5000 + b"]" * 5000, ["not valid TOML", "nested too deeply"]),
])
def test_a_scene_file_that_is_not_utf8_toml_is_named(tmp_path, raw, fragments):
    f = tmp_path / "bad.toml"
    f.write_bytes(raw)
    for load in (read_toml, load_scene):
        with pytest.raises(SceneError) as err:
            load(f)
        assert one_line(err, *fragments).startswith(f"{f}: ")
    with pytest.raises(SceneError) as err:
        read_toml(tmp_path)
    assert one_line(err, "it is a folder").startswith(f"{tmp_path}: ")


# --- 2. monitor names that cannot be a dataset of timeseries.h5 ----------------------------

@pytest.mark.parametrize("name, why", [
    ("", "must not be empty"), (".", "cannot name a file or an HDF5 dataset"), ("a/b", "must hold no '/'"),
    ("time", "a series every run writes"), ("dt", "a series every run writes"),
    ("x\x00y", "must hold no NUL character"), ("x\ty", "control characters"), ("probe", "monitors[0] has this name already"),
])
def test_monitor_names_are_checked_at_load(name, why):
    d = copy.deepcopy(SCENE)
    d["monitors"] = [{"name": "probe", "kind": "pressure", "point": [0.5, 0.5]},
                     {"name": name, "kind": "pressure", "point": [0.5, 0.2]}]
    with pytest.raises(SceneError) as err:
        scene_from_dict(d, "scenes/x.toml")
    assert one_line(err, why).startswith(f"scenes/x.toml: monitors[1].name = {name!r}: ")


# --- 3. hdf5 blocks ----------------------------------------------------------------------

@pytest.fixture
def h5_files(tmp_path):
    with h5py.File(tmp_path / "pts.h5", "w") as h:
        h["position"] = np.array([[0.1, 0.1], [0.2, 0.1]])
        h["flat"] = np.zeros((4, 3))
        h["names"] = np.array([b"a", b"b"])
        h["holes"] = np.array([[0.1, 0.1], [np.nan, 0.2]])
        h.create_group("grp")["inner"] = np.zeros((2, 2))
    (tmp_path / "junk.h5").write_bytes(b"not hdf5\n" * 20)
    raw = (tmp_path / "pts.h5").read_bytes()
    (tmp_path / "cut.h5").write_bytes(raw[: len(raw) // 3])
    (tmp_path / "folder.h5").mkdir()
    return tmp_path


@pytest.mark.parametrize("file, dataset, key, fragments", [
    ("folder.h5", "position", "file", ["is a folder"]),
    ("nowhere.h5", "position", "file", ["cannot read", "no such file"]),
    ("junk.h5", "position", "file", ["not a readable HDF5 file (truncated or damaged?)"]),
    ("cut.h5", "position", "file", ["not a readable HDF5 file (truncated or damaged?)"]),
    ("pts.h5", "missing", "file", ["has no dataset 'missing'", "datasets there: flat, grp/inner"]),
    ("pts.h5", "grp", "dataset", ["a group", "not a dataset"]),
    ("pts.h5", "flat", "dataset", ["expected shape (n, 2), got (4, 3)"]),
    ("pts.h5", "names", "dataset", ["expected numbers"]),
    ("pts.h5", "holes", "dataset", ["nan or inf", "row 1"]),
])
def test_hdf5_block_files_are_checked_before_the_first_step(h5_files, file, dataset, key, fragments):
    source = str(h5_files / "x.toml")
    block = {"kind": "hdf5", "material": "water", "file": file, "dataset": dataset}
    s = scene_from_dict(scene_with("blocks", block), source)
    with pytest.raises(SceneError) as err:
        build_particles(s, np.array([1000.0]), ["tank"])
    value = file if key == "file" else dataset
    assert one_line(err, *fragments).startswith(f"{source}: blocks[2].{key} = {value!r}: ")


@pytest.mark.parametrize("key, value", [("dataset", "/"), ("dataset", ""), ("file", "")])
def test_hdf5_block_names_are_checked_at_load(key, value):
    block = {"kind": "hdf5", "material": "water", "file": "pts.h5", key: value}
    with pytest.raises(SceneError) as err:
        scene_from_dict(scene_with("blocks", block), "scenes/x.toml")
    assert one_line(err).startswith(f"scenes/x.toml: blocks[2].{key} = {value!r}: expected the path of")


# --- 4. integers that would size an allocation -------------------------------------------

@pytest.mark.parametrize("layers, why", [(2 ** 63, "must be <= 100"), (101, "must be <= 100"), (0, "must be >= 1")])
def test_absurd_tank_layers_are_refused(layers, why):
    d = copy.deepcopy(SCENE)
    d["blocks"][1]["layers"] = layers
    with pytest.raises(SceneError) as err:
        scene_from_dict(d, "scenes/x.toml")
    assert one_line(err, why).startswith(f"scenes/x.toml: blocks[1].layers = {layers}: ")


def test_any_integer_key_has_an_upper_bound():
    d = copy.deepcopy(SCENE)
    d["monitors"] = [{"name": "front", "kind": "extent", "axis": 2 ** 63}]
    with pytest.raises(SceneError) as err:
        scene_from_dict(d, "scenes/x.toml")
    assert one_line(err, "must be <= 1000000").startswith(f"scenes/x.toml: monitors[0].axis = {2 ** 63}: ")


# --- 5. FMU files: damaged, not a zip, a model description that is not one --------------

@pytest.fixture(scope="module")
def ship_fmu(tmp_path_factory) -> Path:
    from ship_dynamics.fmu_export import export_ship_fmu

    return export_ship_fmu(tmp_path_factory.mktemp("fmu") / "ship.fmu")


def damaged(src: Path, dest: Path, member: str) -> Path:
    """src with one byte flipped in the middle of member's compressed data."""
    raw = bytearray(src.read_bytes())
    with zipfile.ZipFile(src) as z:
        info = z.getinfo(member)
    raw[info.header_offset + 30 + len(info.filename) + len(info.extra) + info.compress_size // 2] ^= 0xFF
    dest.write_bytes(bytes(raw))
    return dest


def truncated(src: Path, dest: Path) -> Path:
    dest.write_bytes(src.read_bytes()[:1000])
    return dest


def with_description(src: Path, dest: Path, xml: str) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info, xml if info.filename == "modelDescription.xml" else zin.read(info.filename))
    return dest


@pytest.mark.parametrize("make, fragments", [
    (lambda src, d: damaged(src, d, "binaries/linux64/KolkShipSway.so"),
     ["is damaged: its member binaries/linux64/KolkShipSway.so cannot be read"]),
    (lambda src, d: damaged(src, d, "modelDescription.xml"), ["is damaged: its member modelDescription.xml"]),
    (lambda src, d: truncated(src, d), ["is not an FMU (not a zip archive)"]),
    (lambda src, d: with_description(src, d, "<foo/>"), ["root element is <foo>, expected <fmiModelDescription>"]),
    (lambda src, d: with_description(src, d, '<fmiModelDescription fmiVersion="2.0"/>'),
     ["lacks the attribute(s) modelName"]),
    (lambda src, d: with_description(src, d, '<fmiModelDescription fmiVersion="2.0" modelName="m"/>'),
     ["modelDescription.xml is not valid", "'guid' is required"]),
    (lambda src, d: with_description(src, d, "not xml"), ["modelDescription.xml is not XML"]),
])
def test_a_broken_fmu_is_one_line_naming_the_file(ship_fmu, tmp_path, make, fragments):
    bad = make(ship_fmu, tmp_path / "bad.fmu")
    with pytest.raises(FmuCheckError) as err:
        check_fmu(bad, [])
    assert one_line(err, *fragments).startswith(f"FMU file {bad}: ")
    scene = {"coupling": {"macro_step": 1.0, "end_time": 2.0},
             "components": {"ship": {"type": "fmu", "path": str(bad)},
                            "fluid": {"type": "damping", "coefficient": 1.0e6}},
             "connections": ["ship.velocity -> fluid.velocity", "fluid.force -> ship.hydro_force"]}
    with pytest.raises(SceneError) as err:
        cosim_from_dict(scene, "quay.toml")
    assert one_line(err, *fragments).startswith(f"quay.toml: components.ship.path = '{bad}': FMU file {bad}: ")


# --- 6. FMU parameters of the wrong type, or that kolk's ship model cannot take ----------

@pytest.mark.parametrize("key, value, fragments", [
    ("drag_coefficient", True, ["expected a number (the FMU's drag_coefficient is Real)"]),
    ("drag_coefficient", "big", ["expected a number"]),
    ("drag_coefficient", -1.0, ["must be positive (a parameter of kolk's ship model)"]),
    ("ship_mass", 0, ["must be positive"]),
    ("section_scale", -0.5, ["must not be negative"]),
    ("thruster_power", -1.0, ["must not be negative"]),
    ("lateral_area", 1.0e6, ["must be <= 100000 m2"]),
    ("hull_colour", 3.0, ["the FMU has no such variable, not a parameter", "drag_coefficient"]),
    ("velocity", 1.0, ["the FMU's velocity is of causality 'output', not a parameter"]),
])
def test_fmu_parameters_are_checked_against_the_fmu(ship_fmu, key, value, fragments):
    scene = {"coupling": {"macro_step": 1.0, "end_time": 2.0},
             "components": {"ship": {"type": "fmu", "path": str(ship_fmu), "parameters": {key: value}},
                            "fluid": {"type": "damping", "coefficient": 1.0e6}},
             "connections": ["ship.velocity -> fluid.velocity", "fluid.force -> ship.hydro_force"]}
    with pytest.raises(SceneError) as err:
        cosim_from_dict(scene, "quay.toml")
    assert one_line(err, *fragments).startswith(f"quay.toml: components.ship.parameters.{key} = {value!r}: ")
    scene["components"]["ship"]["parameters"] = {"drag_coefficient": 2, "thruster_power": 0}
    ship = cosim_from_dict(scene, "quay.toml").components["ship"]
    assert ship.parameters == {"drag_coefficient": 2.0, "thruster_power": 0.0}


# --- 7. `kolk report` on junk run outputs ------------------------------------------------

def snapshot(path: Path, attrs: dict | None = None, drop: str | None = None) -> Path:
    n = 4
    data = {"position": np.zeros((n, 2)), "velocity": np.zeros((n, 2)), "density": np.full(n, 1000.0),
            "mass": np.ones(n), "material": np.zeros(n, np.int32), "wall_group": np.full(n, -1),
            "phase": np.zeros(n, np.int8)}
    a = {"time": 0.0, "dim": 2, "dx": 0.1, "materials": '["water"]'} if attrs is None else attrs
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as f:
        for k, v in data.items():
            if k != drop:
                f[k] = v
        f.attrs.update(a)
    return path


def test_report_readers_refuse_junk_with_one_line(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    series = run / "timeseries.h5"
    series.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 40)
    for read in (lambda: read_run(run), lambda: report(run)):
        with pytest.raises(SceneError) as err:
            read()
        assert one_line(err, "not a readable HDF5 file (truncated or damaged?)").startswith(f"{series}: ")
    with h5py.File(series, "w") as f:
        f["time"], f["ke"] = np.arange(3.0), np.arange(2.0)
    with pytest.raises(SceneError) as err:
        read_run(run)
    assert one_line(err, "dataset 'ke' has shape (2,): expected 3 samples").startswith(f"{series}: ")

    cases = [
        (snapshot(tmp_path / "a.h5", {"dim": 2, "dx": 0.1, "materials": '["water"]'}),
         "snapshot lacks attribute 'time'"),
        (snapshot(tmp_path / "b.h5", drop="wall_group"), "snapshot lacks dataset 'wall_group'"),
        (snapshot(tmp_path / "c.h5", {"time": 0.0, "dim": 2, "dx": 0.1, "materials": "water"}),
         "snapshot attribute 'materials' = 'water': expected a JSON list"),
        (snapshot(tmp_path / "d.h5", {"time": "noon", "dim": 2, "dx": 0.1, "materials": "[]"}),
         "snapshot attribute 'time' = 'noon': expected a finite number"),
    ]
    cut = tmp_path / "e.h5"
    cut.write_bytes(snapshot(tmp_path / "whole.h5").read_bytes()[:2000])
    cases.append((cut, "not a readable HDF5 file (truncated or damaged?)"))
    for path, fragment in cases:
        with pytest.raises(SceneError) as err:
            read_snapshot(path)
        assert one_line(err, fragment).startswith(f"{path}: ")

    snapshot(run / "snapshots" / "snap_00000.h5", drop="velocity")
    with h5py.File(series, "w") as f:
        f["time"] = np.arange(3.0)
    (run / "run.json").write_text("{not json")
    with pytest.raises(SceneError) as err:
        report(run)
    assert one_line(err, "not a readable run summary (JSON)").startswith(f"{run / 'run.json'}: ")
    (run / "run.json").write_text(json.dumps({"steps": 3}))
    with pytest.raises(SceneError) as err:
        report(run)
    assert one_line(err, "snapshot lacks dataset 'velocity'").startswith(f"{run / 'snapshots' / 'snap_00000.h5'}: ")


def test_open_h5_names_the_file_and_what_it_is(tmp_path):
    with pytest.raises(SceneError) as err:
        with open_h5(tmp_path, "checkpoint"):
            pass
    assert one_line(err) == f"{tmp_path}: is a folder, not a checkpoint"


# --- 8. physical values out of their documented ranges (docs/scenes.md) -----------------

COUPLED = {
    "coupling": {"macro_step": 0.5, "end_time": 20.0},
    "components": {"ship": {"type": "ship"}, "fluid": {"type": "damping", "coefficient": 1.0e6},
                   "paddle": {"type": "paddle", "kind": "flap",
                              "wave": {"depth": 3.0, "height": 0.2, "period": 4.0}}},
    "connections": ["ship.velocity -> fluid.velocity", "fluid.force -> ship.hydro_force"],
}
WALLS = {"walls": [{"name": "tank", "motion": "constant"}]}
TABLE_WALLS = {"walls": [{"name": "tank", "motion": "table", "times": [0.0, 1.0]}]}
SOIL = {"materials[0].friction_angle": 30.0}
JET = {"sources": [{"name": "jet", "min": [0.1, 0.1], "max": [0.2, 0.2], "direction": [1.0, 0.0]}]}


def put(data: dict, key: str, value) -> None:
    """Set the value at a message key such as "materials[0].rho0" or "effects.gravity.g"."""
    *parents, last = key.split(".")
    for part in parents:
        name, _, index = part.partition("[")
        data = data.setdefault(name, {})
        if index:
            data = data[int(index.rstrip("]"))]
    data[last] = value


@pytest.mark.parametrize("key, value, why, extra", [
    ("materials[0].rho0", 1e300, "must be <= 30000 kg/m^3 (", {}),
    ("materials[0].rho0", 1e-300, "must be >= 0.1 kg/m^3 (", {}),
    ("materials[0].viscosity", 1e7, "must be <= 1e+06 Pa s (", {}),
    ("materials[0].max_viscosity", 1e300, "must be <= 1e+06 Pa s (", SOIL),
    ("materials[0].friction_angle", 90.0, "must be < 90 degrees (", {}),
    ("materials[0].cohesion", 1e9, "must be <= 1e+07 Pa (", SOIL),
    ("effects.gravity.g", [0.0, -1e300], "its magnitude 1e+300 m/s^2 must be <= 10000 m/s^2 (", {}),
    ("effects.xsph.eps", 2.0, "must be <= 1 (", {}),
    ("sound.v_max", 1e5, "must be <= 1000 m/s (", {}),
    ("sound.mach", 1e-300, "must be >= 0.001 (", {}),
    ("scene.dx", 1e-7, "must be >= 1e-06 m (", {}),
    ("scene.dx", 2.0, "must be smaller than the domain's smallest side, 1.4 m", {}),
    ("scene.end_time", 1e300, "must be <= 1e+06 s (", {}),
    ("output.snapshot_interval", 1e-9, "1e+08 snapshots up to end_time = 0.1 s: a run writes at most 1,000,000", {}),
    ("output.monitor_interval", 1e-8, "1e+07 monitor records up to end_time = 0.1 s", {}),
    ("domain.max", [1e300, 1.4], "each coordinate must be within -1e+06 to 1e+06 m (", {}),
    ("blocks[0].velocity", [1e4, 0.0], "its speed 10000 m/s must be <= 1000 m/s (", {}),
    ("walls[0].velocity", [0.0, -2000.0], "its speed 2000 m/s must be <= 1000 m/s (", WALLS),
    ("walls[0].omega", 1e9, "must be <= 1000 rad/s (", WALLS),
    ("walls[0].velocities", [[0.0, 0.0], [5e3, 0.0]], "row 1: its speed 5000 m/s must be <= 1000 m/s", TABLE_WALLS),
    ("walls[0].omegas", [0.0, -5e3], "row 1: its angular speed 5000 rad/s must be <= 1000 rad/s", TABLE_WALLS),
    ("sources[0].speed", 1e6, "must be <= 1000 m/s (", JET),
])
def test_sph_values_out_of_range_are_refused_at_load(key, value, why, extra):
    d = copy.deepcopy(SCENE)
    for k, v in extra.items():
        put(d, k, copy.deepcopy(v))
    put(d, key, value)
    with pytest.raises(SceneError) as err:
        scene_from_dict(d, "scenes/x.toml")
    assert one_line(err, why).startswith(f"scenes/x.toml: {key} = {value!r}: ")


@pytest.mark.parametrize("key, value, why, extra", [
    ("coupling.macro_step", 5e-324, "must be >= 1e-06 s (", {}),
    ("coupling.macro_step", 1e-12, "must be >= 1e-06 s (", {}),
    ("coupling.end_time", 1e300, "must be <= 1e+06 s (", {}),
    ("coupling.start_time", -1.7e308, "must be >= -1e+06 s (", {}),
    ("coupling.macro_step", 1e-3, "would take 100,000,000 macro steps from start_time = 0 s to end_time = 100000 s: "
                                  "a run takes at most 10,000,000", {"coupling.end_time": 1e5}),
    ("components.ship.drag_coefficient", 1.7e308, "must be <= 10 (", {}),
    ("components.ship.lateral_area", 1e6, "must be <= 100000 m2 (", {}),
    ("components.ship.ship_mass", 1e300, "must be <= 1e+10 kg (", {}),
    ("components.ship.ship_mass", -1.0, "must be positive", {}),
    ("components.ship.added_mass", 1e300, "must be <= 1e+10 kg (", {}),
    ("components.ship.tunnel_diameter", 1e-300, "must be >= 0.001 m (", {}),
    ("components.ship.water_density", 1e-300, "must be >= 900 kg/m3 (", {}),
    ("components.ship.water_density", 1e300, "must be <= 1300 kg/m3 (", {}),
    ("components.ship.max_substep", 1e-300, "must be >= 0.0001 s (", {}),
    ("components.ship.thruster_power", 1e12, "must be <= 1e+09 W (", {}),
    ("components.ship.power_ramp_time", 1e300, "must be <= 1e+06 s (", {}),
    ("components.fluid.coefficient", 1e300, "must be <= 1e+12 N s/m (", {}),
    ("components.paddle.wave.depth", 1e300, "must be <= 10000 m (", {}),
    ("components.paddle.wave.depth", 1e-300, "must be >= 0.01 m (", {}),
    ("components.paddle.wave.period", 1e300, "must be <= 100 s (", {}),
    ("components.paddle.wave.period", 1e-3, "must be >= 0.1 s (", {}),
    ("components.paddle.wave.height", 0.0, "must be > 0", {}),
    ("components.paddle.ramp_periods", 1e9, "must be <= 100 (", {}),
])
def test_coupled_values_out_of_range_are_refused_at_load(key, value, why, extra):
    d = copy.deepcopy(COUPLED)
    for k, v in extra.items():
        put(d, k, v)
    put(d, key, value)
    with pytest.raises(SceneError) as err:
        cosim_from_dict(d, "quay.toml")
    assert one_line(err, why).startswith(f"quay.toml: {key} = {value!r}: ")


def test_derived_and_overridden_values_are_held_to_the_ranges_too():
    from ship_dynamics.parameters import ShipParameters
    from waves.spec import RegularWave, WaveSpecError

    d = copy.deepcopy(COUPLED)
    d["components"]["paddle"]["wave"] = {"depth": 3.0, "height": 0.2, "wavelength": 1.0e5}
    with pytest.raises(SceneError) as err:
        cosim_from_dict(d, "quay.toml")
    assert one_line(err, "wavelength 100000 m gives a period of", "the period must be <= 100 s").startswith(
        "quay.toml: components.paddle.wave: ")
    with pytest.raises(WaveSpecError, match=r"depth must be <= 10000 m .*, got 1e\+300"):
        RegularWave.from_values(1e300, 0.2, period=4.0)
    with pytest.raises(ValueError, match=r"ShipParameters.lateral_area must be <= 100000 m2 .*, got 1000000.0"):
        ShipParameters(lateral_area=1.0e6)
    s = scene_from_dict(copy.deepcopy(SCENE), "scenes/x.toml")
    for kwargs, message in [({"dx": 1e-7}, "--dx = 1e-07: must be >= 1e-06 m ("),
                            ({"dx": 5.0}, "--dx = 5.0: must be smaller than the domain's smallest side, 1.4 m"),
                            ({"end_time": 1e300}, "--until = 1e+300: must be <= 1e+06 s (")]:
        with pytest.raises(SceneError) as err:
            s.with_overrides(**kwargs)
        assert one_line(err).startswith(f"scenes/x.toml: {message}")


ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(str(p.relative_to(ROOT)) for folder in ("scenes", "coupling/scenes", "tests/data")
                 for p in (ROOT / folder).rglob("*.toml"))


class _UnbuiltSolver:
    """What SPHComponent reads of a solver to list its ports, without building any particles."""

    halo = None  # one rank

    def __init__(self, scene, comm=None):
        self.scene, self.dim = scene, scene.dim
        self.jets = type("Jets", (), {"names": [x.name for x in scene.sources]})()

    def want_force(self, group: str) -> None:
        pass


@pytest.mark.filterwarnings("ignore:.*do not fit depth")  # the seed's (T, L) pairs, `wins` decides
@pytest.mark.parametrize("path", SHIPPED)
def test_every_shipped_scene_loads_within_the_ranges(path, monkeypatch):
    import sph_core.solver
    import coupling.sph_component
    from coupling.cosim import load_cosim

    file = ROOT / path
    if "coupling" in read_toml(file):
        monkeypatch.setattr(sph_core.solver, "Solver", _UnbuiltSolver)  # SPH scenes load; no particles built
        monkeypatch.setattr(coupling.sph_component, "Monitors", lambda solver: None)
        cosim = load_cosim(file)
        assert cosim.settings.steps >= 1 and cosim.connections
    else:
        assert load_scene(file).dx > 0
