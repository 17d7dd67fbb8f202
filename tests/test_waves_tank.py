"""The SPH wave tank: polygon blocks (the beach), the damping zone, gauges recorded through the
coupling, and the flap wall following the paddle component."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coupling.connections import parse_records
from coupling.validation.wave_tank import coupled_scene, zero_crossing
from sph_core import geometry
from sph_core.physics.damping.zone import damp_velocities, damping_zone_for
from sph_core.scene import scene_from_dict
from sph_core.schema import SceneError

WATER = [[0.0, 0.0], [40.0, 0.0], [55.0, 3.0], [0.0, 3.0]]
BEACH = [[40.0, 0.0], [60.0, 4.0], [60.0, 3.7], [41.5, 0.0]]


def test_polygon_holds_its_area_on_the_global_lattice():
    dx = 0.1
    p = geometry.polygon(WATER, dx)
    area = 40 * 3 + 0.5 * 15 * 3
    assert p.shape[0] * dx ** 2 == pytest.approx(area, rel=0.01)
    # the lattice is (k + 1/2) dx, as for boxes whose corners are multiples of dx
    assert np.allclose(np.mod(p[:, :2] / dx - 0.5, 1.0) * (1 - np.mod(p[:, :2] / dx - 0.5, 1.0)), 0, atol=1e-9)


def test_water_and_beach_polygons_tile_without_overlap_or_gap():
    dx = 0.1
    water, beach = geometry.polygon(WATER, dx), geometry.polygon(BEACH, dx)
    both = np.concatenate([water, beach])
    keys = {tuple(k) for k in np.floor(both[:, :2] / dx).astype(int)}
    assert len(keys) == both.shape[0]  # no point in both
    # together they fill their union's lattice points exactly: no gap along the shared slope
    union = geometry.polygon([[0.0, 0.0], [41.5, 0.0], [60.0, 3.7], [60.0, 4.0], [55.0, 3.0], [0.0, 3.0]], dx)
    assert keys == {tuple(k) for k in np.floor(union[:, :2] / dx).astype(int)}


@settings(max_examples=50, deadline=None)
@given(st.floats(0.05, 0.95), st.floats(0.1, 5.0))
def test_a_point_on_a_shared_edge_belongs_to_exactly_one_polygon(s, slope):
    # two triangles sharing the edge (0, 0)-(1, slope)
    left = np.array([[0.0, 0.0], [1.0, slope], [-1.0, slope]])
    right = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, slope]])
    point = np.array([[s, s * slope]])
    assert geometry.inside_polygon(point, left)[0] != geometry.inside_polygon(point, right)[0]


def _scene(block):
    return {"scene": {"name": "t", "dim": 2, "dx": 0.1, "end_time": 0.1},
            "domain": {"min": [-1, -1], "max": [5, 5]},
            "materials": [{"name": "water", "rho0": 1000.0}],
            "blocks": [{"name": "w", "kind": "box", "material": "water", "min": [0, 0], "max": [1, 1]}, block]}


def test_polygon_errors_name_the_key_and_value():
    line = {"name": "b", "kind": "polygon", "material": "water", "wall": "b",
            "vertices": [[2, 0], [3, 1], [4, 2]]}
    with pytest.raises(SceneError, match=r"blocks\[1\]\.vertices = .*encloses no area"):
        scene_from_dict(_scene(line))
    bad = dict(line, vertices=[[2, 0], [3, 1]])
    with pytest.raises(SceneError, match=r"blocks\[1\]\.vertices = .*three or more"):
        scene_from_dict(_scene(bad))


def test_damping_zone_decays_velocity_with_the_quadratic_ramp():
    zone = damping_zone_for((10.0, 0.0, 0.0), (20.0, 0.0, 0.0), 4.0)
    pos = np.array([[5.0, 1.0, 0.0], [15.0, 1.0, 0.0], [20.0, 2.0, 0.0], [30.0, 0.0, 0.0], [15.0, 0.0, 0.0]])
    vel = np.ones((5, 3))
    movable = np.array([True, True, True, True, False])
    damp_velocities(pos, vel, movable, zone, 0.01)
    expected = [1.0, math.exp(-4.0 * 0.25 * 0.01), math.exp(-4.0 * 0.01), math.exp(-4.0 * 0.01), 1.0]
    assert vel[:, 0] == pytest.approx(expected, rel=1e-14)
    assert np.array_equal(vel[:, 0], vel[:, 1])


def test_damping_zone_needs_a_length():
    d = _scene({"name": "w2", "kind": "box", "material": "water", "min": [2, 0], "max": [3, 1]})
    d["effects"] = {"damping": {"start": [1.0, 0.0], "end": [1.0, 0.0]}}
    with pytest.raises(SceneError, match=r"effects\.damping\.end = \[1\.0, 0\.0\]: must differ"):
        scene_from_dict(d)


def test_zero_crossing_of_a_sine():
    t = np.linspace(0.0, 20.0, 4001)
    h, period, n = zero_crossing(t, 0.3 + 0.4 * np.sin(2 * np.pi * t / 2.5 + 0.3))
    assert n == 7
    assert h == pytest.approx(0.8, rel=1e-3)
    assert period == pytest.approx(2.5, rel=1e-4)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    from coupling.cosim import run_cosim

    with pytest.warns(UserWarning, match="wavelength 10 m is impossible for period 2.5 s"):
        cosim = coupled_scene("short", dx=0.1, end_time=1.0)  # the seed's table 1 pair (NOTES.md item 3)
    series = run_cosim(cosim, out=tmp_path_factory.mktemp("tank"))
    return cosim, series


def test_flap_wall_follows_the_paddle_angle(short_run):
    cosim, series = short_run
    solver = cosim.components["fluid"].solver
    rot = solver.walls.rot[solver.group_index("flap")]
    sph_angle = -math.atan2(rot[1, 0], rot[0, 0])  # top towards +x positive, as the paddle's
    paddle_angle = series["paddle.angle"][-1]
    assert paddle_angle > 0.005  # the ramp has started to tilt the flap towards the beach
    # trapezoidal rule on the paddle's angular velocity: second order in the macro step
    assert sph_angle == pytest.approx(paddle_angle, rel=2e-3)


def test_gauges_are_recorded_and_the_wave_starts_at_the_paddle(short_run):
    cosim, series = short_run
    near, far = series["fluid.gauge_x05"], series["fluid.gauge_x39_5"]
    assert near.size == far.size == series["time"].size == 41
    assert far[0] == pytest.approx(3.0, abs=0.01)  # the still-water level
    assert np.ptp(far) < 0.005  # nothing has reached 39.5 m after 1 s
    assert np.all(np.isfinite(near))


def test_record_names_an_output_port(short_run):
    cosim, _ = short_run
    with pytest.raises(SceneError, match=r"coupling\.record\[1\] = 'fluid\.nowhere': component 'fluid' has no output"):
        parse_records(["fluid.gauge_x05", "fluid.nowhere"], cosim.components, "s.toml")
    with pytest.raises(SceneError, match="recorded twice"):
        parse_records(["paddle.angle", "paddle.angle"], cosim.components, "s.toml")


def test_finished_runs_are_kept_and_reported_together(tmp_path):
    from coupling.validation.wave_tank import load_runs, save_run

    t = np.linspace(0, 10, 11)
    for wave, dx in (("long", 0.05), ("short", 0.1), ("short", 0.05)):
        save_run({"name": wave, "dx": dx, "measured_H": 0.3, "_series": (t, 0 * t, 1 + t)}, tmp_path / f"{wave}_dx{dx:g}")
    runs = load_runs(tmp_path)
    assert [(r["name"], r["dx"]) for r in runs] == [("short", 0.1), ("short", 0.05), ("long", 0.05)]
    assert np.array_equal(runs[0]["_series"][2], 1 + t)
