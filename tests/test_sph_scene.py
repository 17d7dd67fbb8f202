"""Scene loading (sph_core.scene, sph_core.schema, sph_core.particles): a bad scene fails
before any work with a one-line SceneError naming the file, the key and the value.

Each case mutates one thing in a small valid 2D scene (a water box in an open "tank").
None of these tests compiles a numba kernel: every error is raised before the first pass.
"""
import copy

import h5py
import numpy as np
import pytest

from sph_core.particles import build_particles
from sph_core.scene import WALL_LAYERS, load_scene, scene_from_dict
from sph_core.schema import SceneError
from sph_core.solver import Solver

SOURCE = "cases/box.toml"

BASE = {
    "scene": {"name": "t", "dim": 2, "dx": 0.02, "end_time": 0.1},
    "domain": {"min": [-0.1, -0.1], "max": [1.1, 1.3]},
    "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3}],
    "blocks": [
        {"kind": "box", "material": "water", "min": [0, 0], "max": [1, 1]},
        {"kind": "tank", "material": "water", "wall": "tank", "min": [0, 0], "max": [1, 1.2]},
    ],
    "effects": {"gravity": {}, "viscosity": {}, "xsph": {}},
}

BASE_TOML = """\
[scene]
name = "t"
dim = 2
dx = 0.02
end_time = 0.1

[domain]
min = [-0.1, -0.1]
max = [1.1, 1.3]

[[materials]]
name = "water"
rho0 = 1000.0
viscosity = 1e-3

[[blocks]]
kind = "box"
material = "water"
min = [0, 0]
max = [1, 1]

[[blocks]]
kind = "tank"
material = "water"
wall = "tank"
min = [0, 0]
max = [1, 1.2]

[effects.gravity]
[effects.viscosity]
[effects.xsph]
"""


def base():
    return copy.deepcopy(BASE)


def one_line_error(err, source, *fragments):
    msg = str(err.value)
    assert "\n" not in msg, msg
    assert msg.startswith(f"{source}: "), msg
    for f in fragments:
        assert f in msg, f"{f!r} not in {msg!r}"
    return msg


def assert_load_fails(data, *fragments):
    with pytest.raises(SceneError) as err:
        scene_from_dict(data, SOURCE)
    return one_line_error(err, SOURCE, *fragments)


def assert_build_fails(data, *fragments, source=SOURCE):
    """Errors that need the particles: raised by Solver() before any kernel runs, and
    by build_particles itself."""
    scene = scene_from_dict(data, source)
    with pytest.raises(SceneError) as err:
        Solver(scene)
    msg = one_line_error(err, source, *fragments)
    groups = list(dict.fromkeys(b.wall for b in scene.blocks if b.wall is not None))
    with pytest.raises(SceneError) as err2:
        build_particles(scene, np.array([m.rho0 for m in scene.materials]), groups)
    assert str(err2.value) == msg
    return msg


# --- a valid scene -----------------------------------------------------------------------

def test_valid_minimal_scene_loads_with_its_defaults():
    s = scene_from_dict(base(), SOURCE)
    assert (s.source, s.name, s.dim, s.dx, s.end_time) == (SOURCE, "t", 2, 0.02, 0.1)
    assert s.domain == ((-0.1, -0.1), (1.1, 1.3))
    assert [m.name for m in s.materials] == ["water"]
    assert s.materials[0].rho0 == 1000.0 and s.materials[0].viscosity == 1e-3
    fluid, tank = s.blocks
    assert (fluid.kind, fluid.wall, fluid.key) == ("box", None, "blocks[0]")
    assert (tank.kind, tank.wall, tank.key) == ("tank", "tank", "blocks[1]")
    assert tank.params["layers"] == WALL_LAYERS and tank.params["open_top"] is True
    assert fluid.velocity == (0.0, 0.0, 0.0)
    assert s.effects["gravity"]["g"] == (0.0, -9.81)
    assert s.effects["xsph"]["eps"] == 0.1  # seed sec. 2.3
    assert s.effects["viscosity"]["law"] == "newtonian"
    assert s.walls == () and s.v_max is None


def test_valid_scene_builds_its_particles():
    s = scene_from_dict(base(), SOURCE)
    p = build_particles(s, np.array([1000.0]), ["tank"])
    n_fluid = 50 * 50  # [0, 1]^2 at dx = 0.02, lattice at cell centres
    # tank: 3 layers around [0, 1] x [0, 1.2], open top: (56 x 63) - (50 x 60)
    n_wall = (50 + 2 * 3) * (60 + 3) - 50 * 60
    assert p.n == n_fluid + n_wall
    assert np.count_nonzero(p.group < 0) == n_fluid
    assert np.all(p.movable == (p.group < 0))
    assert np.allclose(p.mass, 1000.0 * 0.02**2, rtol=1e-14)
    assert np.all(p.pos[:, 2] == 0.0)


def test_valid_toml_file_loads_like_the_dict(tmp_path):
    f = tmp_path / "box.toml"
    f.write_text(BASE_TOML)
    s = load_scene(f)
    d = scene_from_dict(base(), str(f))
    assert s == d
    assert s.source == str(f)


# --- unknown keys --------------------------------------------------------------------------

def test_unknown_top_level_key():
    d = base()
    d["solver"] = {"cfl": 0.3}
    assert_load_fails(d, "solver = {'cfl': 0.3}", "unknown key")


def test_unknown_key_in_scene_table():
    d = base()
    d["scene"]["colour"] = "red"
    msg = assert_load_fails(d, "scene.colour = 'red'", "unknown key")
    assert "dx" in msg  # it lists the keys it knows there


def test_unknown_key_in_block():
    d = base()
    d["blocks"][1]["layer"] = 4  # typo of "layers"
    assert_load_fails(d, "blocks[1].layer = 4", "unknown key")


def test_unknown_key_in_effect():
    d = base()
    d["effects"]["xsph"]["epsilon"] = 0.2
    assert_load_fails(d, "effects.xsph.epsilon = 0.2", "unknown key")


def test_unknown_key_in_material():
    d = base()
    d["materials"][0]["density"] = 1000.0
    assert_load_fails(d, "materials[0].density = 1000.0", "unknown key")


# --- wrong types and impossible values ----------------------------------------------------

@pytest.mark.parametrize("table, key, value, shown", [
    ("scene", "dx", "0.02", "scene.dx = '0.02'"),
    ("scene", "dx", True, "scene.dx = True"),
    ("scene", "end_time", False, "scene.end_time = False"),
    ("scene", "end_time", [0.1], "scene.end_time = [0.1]"),
    ("scene", "dim", 2.0, "scene.dim = 2.0"),
    ("scene", "dim", True, "scene.dim = True"),
    ("scene", "name", 7, "scene.name = 7"),
])
def test_wrong_type_in_scene_table(table, key, value, shown):
    d = base()
    d[table][key] = value
    assert_load_fails(d, shown, "expected")


def test_bool_is_not_a_number_for_material_density():
    d = base()
    d["materials"][0]["rho0"] = True
    assert_load_fails(d, "materials[0].rho0 = True", "expected a number")


def test_bool_is_not_a_coordinate():
    d = base()
    d["blocks"][0]["max"] = [1, True]
    assert_load_fails(d, "blocks[0].max = [1, True]", "expected a list of 2 numbers")


def test_string_for_block_velocity():
    d = base()
    d["blocks"][0]["velocity"] = "1.0, 0.0"
    assert_load_fails(d, "blocks[0].velocity = '1.0, 0.0'", "expected a list of 2 numbers")


@pytest.mark.parametrize("dx", [0, 0.0, -0.02])
def test_dx_must_be_positive(dx):
    d = base()
    d["scene"]["dx"] = dx
    assert_load_fails(d, f"scene.dx = {dx!r}", "must be > 0")


@pytest.mark.parametrize("t", [0, -1.0])
def test_end_time_must_be_positive(t):
    d = base()
    d["scene"]["end_time"] = t
    assert_load_fails(d, f"scene.end_time = {t!r}", "must be > 0")


@pytest.mark.parametrize("key", ["dx", "end_time"])
def test_non_finite_dx_and_end_time_are_rejected_at_load(key):
    d = base()
    d["scene"][key] = float("inf")
    assert_load_fails(d, f"scene.{key} = inf")


@pytest.mark.parametrize("dim", [1, 4, 0, -2])
def test_dim_must_be_2_or_3(dim):
    d = base()
    d["scene"]["dim"] = dim
    assert_load_fails(d, f"scene.dim = {dim}", "must be 2 or 3")


def test_vectors_must_match_dim():
    d = base()
    d["scene"]["dim"] = 3
    assert_load_fails(d, "domain.min = [-0.1, -0.1]", "expected a list of 3 numbers")


def test_domain_max_must_exceed_min():
    d = base()
    d["domain"]["max"] = [1.1, -0.2]
    assert_load_fails(d, "domain.max = [1.1, -0.2]", "must exceed min")


def test_block_max_must_exceed_min():
    d = base()
    d["blocks"][0]["max"] = [0.0, 1.0]
    assert_load_fails(d, "blocks[0].max = [0.0, 1.0]", "must exceed min")


# --- references to things that do not exist ------------------------------------------------

def test_unknown_material_in_block():
    d = base()
    d["blocks"][0]["material"] = "mud"
    assert_load_fails(d, "blocks[0].material = 'mud'", "no such material", "water")


def test_unknown_block_kind():
    d = base()
    d["blocks"][0]["kind"] = "sphere"
    assert_load_fails(d, "blocks[0].kind = 'sphere'", "must be one of")


def test_unknown_effect_name():
    d = base()
    d["effects"]["magnetism"] = {}
    assert_load_fails(d, "effects.magnetism = {}", "unknown effect", "gravity", "viscosity", "xsph")


def test_effect_must_be_a_table():
    d = base()
    d["effects"]["gravity"] = True
    assert_load_fails(d, "effects.gravity = True", "expected a table")


def test_unknown_viscosity_law():
    d = base()
    d["effects"]["viscosity"] = {"law": "bingham"}
    assert_load_fails(d, "effects.viscosity.law = 'bingham'", "must be one of")


@pytest.mark.parametrize("mach", [0.2, 0.0, -0.05])
def test_sound_mach_above_the_weakly_compressible_limit_or_not_positive(mach):
    d = base()
    d["sound"] = {"v_max": 2.0, "mach": mach}
    assert_load_fails(d, f"sound.mach = {mach!r}")


def test_sound_mach_sets_the_speed_of_sound():
    d = base()
    d["sound"] = {"mach": 0.05}  # v_max estimated (free fall), c = 20 v_max
    s = Solver(scene_from_dict(d, SOURCE))
    assert s.eos.c == pytest.approx(20.0 * s.v_max)
    d["sound"] = {"v_max": 3.0}
    assert Solver(scene_from_dict(d, SOURCE)).eos.c == pytest.approx(30.0)


@pytest.mark.parametrize("support", [1.5, 6.5])
def test_kernel_support_outside_its_range(support):
    d = base()
    d["scene"]["support"] = support
    assert_load_fails(d, f"scene.support = {support!r}")


@pytest.mark.parametrize("skin", [-0.1, 0.6])
def test_neighbour_list_skin_outside_its_range(skin):
    d = base()
    d["scene"]["skin"] = skin
    assert_load_fails(d, f"scene.skin = {skin!r}")


def test_kernel_support_sets_h_and_thickens_tank_walls_to_cover_it():
    d = base()
    d["scene"]["support"] = 4.0
    s = Solver(scene_from_dict(d, SOURCE))
    assert s.h == pytest.approx(4.0 * 0.02)
    (tank,) = [b for b in s.scene.blocks if b.kind == "tank"]
    assert tank.params["layers"] == 4
    p = s.particles
    assert p.pos[p.group >= 0, 1].min() == pytest.approx(-3.5 * 0.02)  # the fourth layer's centres


def test_wall_motion_for_a_group_no_block_has():
    d = base()
    d["walls"] = [{"name": "paddle", "motion": "constant", "velocity": [0.1, 0.0]}]
    assert_load_fails(d, "walls[0].name = 'paddle'", "no block has wall = 'paddle'")


def test_wall_motion_for_an_existing_group_loads():
    d = base()
    d["walls"] = [{"name": "tank", "motion": "constant", "velocity": [0.1, 0.0], "omega": 0.5}]
    s = scene_from_dict(d, SOURCE)
    (m,) = s.walls
    assert (m.group, m.kind, m.velocity, m.omega) == ("tank", "constant", (0.1, 0.0, 0.0),
                                                       (0.0, 0.0, 0.5))


@pytest.mark.parametrize("key, value", [
    ("velocities", [["a", 0.0], [0.0, 0.0]]),
    ("omegas", ["fast", 0.0]),
])
def test_wall_table_with_strings_is_a_scene_error(key, value):
    d = base()
    d["walls"] = [{"name": "tank", "motion": "table", "times": [0.0, 1.0], key: value}]
    assert_load_fails(d, f"walls[0].{key} = ")


def test_tank_without_wall_group():
    d = base()
    del d["blocks"][1]["wall"]
    assert_load_fails(d, "blocks[1].wall = None", "wall group")


def test_scene_without_fluid_block():
    d = base()
    del d["blocks"][0]
    assert_load_fails(d, "blocks", "no fluid block")


# --- errors found when the particles are built ---------------------------------------------

def test_particles_outside_the_domain():
    d = base()
    d["domain"]["max"] = [1.1, 1.0]  # the tank walls reach y = 1.2
    msg = assert_build_fails(d, "blocks[1]", "outside the domain", "e.g. at [")
    # the example particle is one of the tank's, above y = 1
    at = msg.split("e.g. at [")[1].split("]")[0]
    assert float(at.split(",")[1]) > 1.0


def test_fluid_block_outside_the_domain_names_the_fluid_block():
    d = base()
    d["domain"]["min"] = [0.3, -0.1]
    assert_build_fails(d, "blocks[0]", "outside the domain")


def test_outside_domain_message_shows_the_domain_as_plain_numbers():
    d = base()
    d["domain"]["max"] = [1.1, 1.0]
    assert_build_fails(d, "(domain [-0.1, -0.1] to [1.1, 1.0])")


def test_fluid_overlapping_a_wall_block_names_the_fluid_block():
    d = base()
    d["blocks"][1]["max"] = [0.5, 1.2]  # the tank's right wall cuts through the water
    msg = assert_build_fails(d, "blocks[0]:", "overlap wall block blocks[1]")
    # fluid at x > 0.5 overlaps the wall lattice, which continues the fluid's lattice
    at = msg.split("e.g. at [")[1].split("]")[0]
    assert float(at.split(",")[0]) > 0.5


def test_named_fluid_block_overlapping_wall():
    d = base()
    d["blocks"][0]["name"] = "water column"
    d["blocks"][1]["min"] = [0.0, 0.5]  # tank floor inside the water
    assert_build_fails(d, "blocks[0]:", "overlap wall block blocks[1]")


def test_fluid_touching_but_not_overlapping_the_wall_builds():
    """The tank's lattice continues the fluid's: the nearest wall particle is dx away."""
    from scipy.spatial import cKDTree

    s = scene_from_dict(base(), SOURCE)
    p = build_particles(s, np.array([1000.0]), ["tank"])
    d, _ = cKDTree(p.pos[p.group >= 0]).query(p.pos[p.group < 0])
    assert d.min() == pytest.approx(s.dx, rel=1e-9)


# --- hdf5 blocks ---------------------------------------------------------------------------

def hdf5_scene(tmp_path, file, dataset=None):
    text = BASE_TOML.replace('kind = "box"\nmaterial = "water"\nmin = [0, 0]\nmax = [1, 1]',
                             f'kind = "hdf5"\nmaterial = "water"\nfile = "{file}"'
                             + (f'\ndataset = "{dataset}"' if dataset else ""))
    assert text != BASE_TOML
    f = tmp_path / "h5.toml"
    f.write_text(text)
    return load_scene(f), str(f)


def test_hdf5_block_loads_relative_to_the_scene_file(tmp_path):
    pts = np.array([[0.01, 0.01], [0.03, 0.01], [0.5, 0.5]])
    with h5py.File(tmp_path / "fluid.h5", "w") as h:
        h["position"] = pts
    s, _ = hdf5_scene(tmp_path, "fluid.h5")
    p = build_particles(s, np.array([1000.0]), ["tank"])
    fluid = p.pos[p.group < 0]
    assert np.array_equal(fluid[:, :2], pts) and np.all(fluid[:, 2] == 0.0)


def test_missing_hdf5_file(tmp_path):
    s, src = hdf5_scene(tmp_path, "nowhere.h5")
    assert_build_fails_scene(s, src, "blocks[0].file = 'nowhere.h5'", "cannot read")


def test_hdf5_file_that_is_not_hdf5(tmp_path):
    (tmp_path / "junk.h5").write_bytes(b"not an hdf5 file\n" * 10)
    s, src = hdf5_scene(tmp_path, "junk.h5")
    assert_build_fails_scene(s, src, "blocks[0].file = 'junk.h5'", "cannot read")


def test_hdf5_file_without_the_dataset(tmp_path):
    with h5py.File(tmp_path / "other.h5", "w") as h:
        h["xyz"] = np.zeros((3, 2))
    s, src = hdf5_scene(tmp_path, "other.h5")
    assert_build_fails_scene(s, src, "blocks[0].file = 'other.h5'", "dataset 'position'")


def test_hdf5_dataset_of_wrong_shape(tmp_path):
    with h5py.File(tmp_path / "flat.h5", "w") as h:
        h["pts"] = np.zeros((4, 3))  # 3D points in a 2D scene
    s, src = hdf5_scene(tmp_path, "flat.h5", dataset="pts")
    assert_build_fails_scene(s, src, "blocks[0].dataset = 'pts'", "(n, 2)", "(4, 3)")


def assert_build_fails_scene(scene, source, *fragments):
    with pytest.raises(SceneError) as err:
        Solver(scene)
    one_line_error(err, source, *fragments)


# --- the TOML file path --------------------------------------------------------------------

def test_missing_scene_file(tmp_path):
    f = tmp_path / "absent.toml"
    with pytest.raises(SceneError) as err:
        load_scene(f)
    one_line_error(err, str(f), "not found")


def test_scene_path_that_is_a_directory(tmp_path):
    with pytest.raises(SceneError) as err:
        load_scene(tmp_path)
    one_line_error(err, str(tmp_path), "not found")


def test_invalid_toml(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text(BASE_TOML.replace("dx = 0.02", "dx 0.02"))
    with pytest.raises(SceneError) as err:
        load_scene(f)
    one_line_error(err, str(f), "not valid TOML", "line 4")


def test_toml_errors_name_the_file(tmp_path):
    f = tmp_path / "typo.toml"
    f.write_text(BASE_TOML.replace("[effects.xsph]", "[effects.xsph]\nepsilon = 0.2"))
    with pytest.raises(SceneError) as err:
        load_scene(f)
    one_line_error(err, str(f), "effects.xsph.epsilon = 0.2", "unknown key")


def test_toml_string_for_dx_names_file_key_and_value(tmp_path):
    f = tmp_path / "dx.toml"
    f.write_text(BASE_TOML.replace("dx = 0.02", 'dx = "2 cm"'))
    with pytest.raises(SceneError) as err:
        load_scene(f)
    one_line_error(err, str(f), "scene.dx = '2 cm'", "expected a number")


def test_toml_particles_outside_domain_name_the_file(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(BASE_TOML.replace("max = [1.1, 1.3]", "max = [0.9, 1.3]"))
    s = load_scene(f)
    with pytest.raises(SceneError) as err:
        Solver(s)
    one_line_error(err, str(f), "blocks[0]", "outside the domain")


def test_base_toml_is_the_base_dict():
    import tomllib

    assert tomllib.loads(BASE_TOML) == BASE


@pytest.mark.parametrize("value", [1.5, -0.1])
def test_wall_repulsion_out_of_range_names_key_and_value(value):
    d = base()
    d["boundary"] = {"repulsion": value}
    assert_load_fails(d, "boundary.repulsion", repr(value), "spacings")


def test_wall_repulsion_zero_switches_the_safety_net_off():
    d = base()
    d["boundary"] = {"repulsion": 0.0}
    assert scene_from_dict(d, SOURCE).wall_repulsion == 0.0
    assert scene_from_dict(base(), SOURCE).wall_repulsion == 0.75


@pytest.mark.parametrize("dim", (2, 3))
@pytest.mark.parametrize("open_top", (True, False))
def test_tank_walls_are_the_outer_box_less_the_inner_one(dim, open_top):
    """geometry.tank builds its walls slice by slice: the same points, in the same order, as
    the outer lattice box with the inner box taken out."""
    from sph_core import geometry

    lo, hi, dx, layers = [0.0, 0.1, -0.2][:dim], [1.03, 0.5, 0.3][:dim], 0.05, 3
    walls = geometry.tank(lo, hi, dx, layers, open_top)
    outer_lo = np.array(lo) - layers * dx
    outer_hi = np.array(hi) + layers * dx
    if open_top:
        outer_hi[-1] = hi[-1]
    box = geometry.box(outer_lo, outer_hi, dx)[:, :dim]
    want = box[~np.all((box > lo) & (box < hi), axis=1)]
    assert np.array_equal(walls[:, :dim], want)
    assert len(want) > layers * 2 * (hi[0] - lo[0]) / dx


def test_a_grid_too_big_for_int32_cell_keys_is_refused_before_allocating():
    data = base()
    data["domain"] = {"min": [-1.0e3, -1.0e3], "max": [1.0e3, 1.0e3]}
    data["scene"]["dx"] = 1.0e-4
    data["blocks"] = [{"name": "w", "kind": "box", "material": "water", "min": [0, 0], "max": [0.01, 0.01]}]
    with pytest.raises(SceneError, match="at most 2\\^31"):
        Solver(scene_from_dict(data, SOURCE))
