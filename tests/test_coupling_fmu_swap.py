"""The ship swapped for its FMU by changing only the [components.ship] table gives the same coupled run."""
from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from coupling.cosim import load_cosim, run_cosim
from ship_dynamics.fmu_export import export_ship_fmu

SCENE = Path(__file__).resolve().parents[1] / "coupling" / "scenes" / "ship_damping.toml"


@pytest.fixture(scope="module")
def ship_fmu(tmp_path_factory) -> Path:
    return export_ship_fmu(tmp_path_factory.mktemp("fmu") / "ship.fmu")  # seed defaults, C_D = 1


def scene(ship_table: dict, order: str, inputs: str) -> dict:
    data = tomllib.loads(SCENE.read_text())
    data["coupling"].update(order=order, inputs=inputs, macro_step=2.0)
    data["components"]["ship"] = ship_table
    return data


def max_relative_difference(a: dict, b: dict) -> float:
    return max(float(np.max(np.abs(a[k] - b[k])) / np.max(np.abs(b[k]))) for k in b if k != "time")


@pytest.mark.parametrize("order, inputs", [("gauss-seidel", "hold"), ("jacobi", "extrapolate")])
def test_fmu_ship_gives_the_native_trajectory(ship_fmu, order, inputs):
    native = run_cosim(load_cosim(scene({"type": "ship", "drag_coefficient": 0.5, "thruster_power": 2.0e6},
                                        order, inputs)))
    fmu = run_cosim(load_cosim(scene({"type": "fmu", "path": str(ship_fmu),
                                      "parameters": {"drag_coefficient": 0.5, "thruster_power": 2.0e6}},
                                     order, inputs)))
    np.testing.assert_array_equal(fmu["time"], native["time"])
    assert max_relative_difference(fmu, native) < 1e-9
    assert native["ship.velocity->fluid.velocity"][-1] > 0.1  # it moved: 300 macro steps of a real manoeuvre


def test_fmu_path_is_relative_to_the_scene_file(ship_fmu):
    path = ship_fmu.parent / "swapped.toml"
    path.write_text(f"""connections = ["ship.velocity -> fluid.velocity", "fluid.force -> ship.hydro_force"]
[coupling]
macro_step = 1.0
end_time = 3.0
[components.ship]
type = "fmu"
path = "{ship_fmu.name}"
[components.fluid]
type = "damping"
coefficient = 1.0e6
""")
    cosim = load_cosim(path)
    assert cosim.components["ship"].path == ship_fmu
    assert run_cosim(cosim)["ship.velocity->fluid.velocity"][-1] > 0.0


UNBERTHING = Path(__file__).resolve().parents[1] / "scenes" / "unberthing_2d.toml"


def unberthing(ship_table: dict, end_time: float, dx: float | None = None):
    from coupling.cosim import cosim_from_dict

    data = tomllib.loads(UNBERTHING.read_text())
    data["coupling"]["end_time"] = end_time
    data["components"]["ship"] = ship_table
    if dx is not None:
        data["components"]["fluid"]["dx"] = dx
    return cosim_from_dict(data, str(UNBERTHING), UNBERTHING.parent)


def test_unberthing_scour_is_the_same_with_the_fmu_ship(ship_fmu):
    """scenes/unberthing_2d.toml for 0.3 s at dx = 0.8 m: only [components.ship] changes."""
    def run(ship_table):
        cosim = unberthing(ship_table, 0.3, 0.8)
        series = run_cosim(cosim)
        p = cosim.components["fluid"].solver.particles
        return series, p.pos[np.argsort(p.ids)]

    native, x_native = run({"type": "ship", "power_ramp_time": 5.0})
    fmu, x_fmu = run({"type": "fmu", "path": str(ship_fmu), "parameters": {"power_ramp_time": 5.0}})
    assert native["ship.jet_velocity->fluid.tunnel.jet_velocity"][-1] > 3.0  # the jet is on
    for key in ("fluid.scour_x0_5", "fluid.scour_x2", "ship.velocity->fluid.hull.speed"):
        np.testing.assert_allclose(fmu[key], native[key], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x_fmu, x_native, rtol=0, atol=1e-12)


def test_an_fmu_ship_run_stopped_and_resumed_is_the_run_through(ship_fmu, tmp_path):
    """The FMU's state goes into the checkpoint serialized by FMI; dx = 0.8 m, 1 s."""
    ship = {"type": "fmu", "path": str(ship_fmu), "parameters": {"power_ramp_time": 5.0}}
    through = run_cosim(unberthing(ship, 1.0, 0.8), out=tmp_path / "through")
    run_cosim(unberthing(ship, 1.0, 0.8), out=tmp_path / "split", max_steps=4)
    split = run_cosim(unberthing(ship, 1.0, 0.8), out=tmp_path / "split", resume=True)
    assert through.keys() == split.keys()
    for key in through:
        assert np.array_equal(through[key], split[key], equal_nan=True), key
    assert through["ship.velocity->fluid.hull.speed"][-1] > 0.0


def test_an_fmu_that_cannot_serialize_its_state_is_named_at_the_start(ship_fmu, tmp_path, capsys):
    from sph_core.schema import SceneError

    data = scene({"type": "fmu", "path": str(ship_fmu)}, "gauss-seidel", "hold")
    data["coupling"]["end_time"] = 4.0
    cosim = load_cosim(data)
    cosim.components["ship"].can_serialize = False  # as an FMU without canSerializeFMUstate
    with pytest.raises(SceneError, match="checkpoints asked for, but component 'ship', FMU file .*cannot "
                                         "serialize its state .*export it with state serialization"):
        run_cosim(cosim, out=tmp_path / "asked", checkpoint_every=300.0)
    run_cosim(cosim, out=tmp_path / "default")
    err = capsys.readouterr().err
    assert "kolk: warning: component 'ship'" in err and "this run writes no checkpoints" in err
    assert not (tmp_path / "default" / "checkpoint.h5").exists()
    assert '"checkpoints": false' in (tmp_path / "default" / "run.json").read_text()
