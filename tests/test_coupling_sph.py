"""The SPH solver as a coupled component: a ship model pushes a piston into a tank."""
from pathlib import Path

import numpy as np
import pytest

from coupling.cosim import load_cosim, run_cosim
from sph_core.output import read_timeseries

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def coupled(tmp_path_factory):
    out = tmp_path_factory.mktemp("ship_piston")
    cosim = load_cosim(DATA / "ship_piston.toml")
    series = run_cosim(cosim, out=out)
    return cosim, series, out


def test_every_exchanged_signal_is_recorded(coupled):
    _, series, out = coupled
    ts = read_timeseries(out / "timeseries.h5")
    for label in ("ship.velocity->sph.piston.speed", "sph.piston.axial_force->ship.hydro_force"):
        assert label in ts and ts[label].size == ts["time"].size == 21


def test_piston_moves_with_the_held_ship_velocity(coupled):
    cosim, series, _ = coupled
    sph = cosim.components["sph"]
    v = series["ship.velocity->sph.piston.speed"]
    # Gauss-Seidel: the ship advances first, the piston then holds its new velocity
    expected = np.sum(v[1:]) * 0.01
    assert sph.solver.walls.disp[sph.solver.group_index("piston"), 0] == pytest.approx(expected, rel=1e-12)
    assert expected > 0.01


def test_water_pushes_back_on_the_piston(coupled):
    _, series, _ = coupled
    f = series["sph.piston.axial_force->ship.hydro_force"]
    hydrostatic = 0.5 * 1000.0 * 9.81 * 0.3 ** 2  # per metre of span
    assert f[0] == pytest.approx(-hydrostatic, rel=0.15)
    assert np.all(f < 0)


def test_unknown_sph_port_is_a_scene_error(tmp_path):
    text = (DATA / "ship_piston.toml").read_text().replace("sph.piston.speed", "sph.hull.speed")
    (tmp_path / "bad.toml").write_text(text)
    (tmp_path / "piston_tank.toml").write_text((DATA / "piston_tank.toml").read_text())
    from sph_core.schema import SceneError

    with pytest.raises(SceneError, match="hull.speed"):
        load_cosim(tmp_path / "bad.toml")


def test_extrapolated_inputs_follow_their_slope_inside_the_macro_step():
    from coupling.cosim import load_cosim as load

    sph = load(DATA / "ship_piston.toml").components["sph"]
    sph.initialise(0.0)
    H, a = 0.02, 3.0  # piston accelerating at a [m/s^2] from rest
    sph.set_inputs({"piston.speed": 0.0})
    sph.set_input_slopes({"piston.speed": a})
    sph.advance(0.0, H)
    s = sph.solver
    assert s.steps > 5  # sub-steps inside the macro step
    # midpoint rule on a linear velocity: the displacement a H^2 / 2 exactly
    assert s.walls.disp[s.group_index("piston"), 0] == pytest.approx(0.5 * a * H * H, rel=1e-12)
    # held inputs: a new set_inputs drops the slopes
    sph.set_inputs({"piston.speed": 0.0})
    sph.advance(H, H)
    assert s.walls.disp[s.group_index("piston"), 0] == pytest.approx(0.5 * a * H * H, rel=1e-12)


def test_a_non_finite_position_stops_the_component_even_with_a_finite_velocity():
    from coupling.component import ComponentError
    from coupling.cosim import load_cosim as load

    sph = load(DATA / "ship_piston.toml").components["sph"]
    sph.initialise(0.0)
    sph.set_inputs({"piston.speed": 0.0})
    p = sph.solver.particles
    p.pos[int(np.flatnonzero(p.movable)[0])] = np.nan
    with pytest.raises(ComponentError, match=r"'sph': non-finite state at t = 0.01 s \(step \d+\): \d+ particles"):
        sph.advance(0.0, 0.01)
