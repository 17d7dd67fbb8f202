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


def test_unberthing_scour_is_the_same_with_the_fmu_ship(ship_fmu):
    """scenes/unberthing_2d.toml for 0.3 s: only [components.ship] changes."""
    path = Path(__file__).resolve().parents[1] / "scenes" / "unberthing_2d.toml"

    def run(ship_table):
        from coupling.cosim import cosim_from_dict

        data = tomllib.loads(path.read_text())
        data["coupling"]["end_time"] = 0.3
        data["components"]["ship"] = ship_table
        cosim = cosim_from_dict(data, str(path), path.parent)
        series = run_cosim(cosim)
        p = cosim.components["fluid"].solver.particles
        return series, p.pos[np.argsort(p.ids)]

    native, x_native = run({"type": "ship", "power_ramp_time": 5.0})
    fmu, x_fmu = run({"type": "fmu", "path": str(ship_fmu), "parameters": {"power_ramp_time": 5.0}})
    assert native["ship.jet_velocity->fluid.tunnel.jet_velocity"][-1] > 3.0  # the jet is on
    for key in ("fluid.scour_x0_5", "fluid.scour_x2", "ship.velocity->fluid.hull.speed"):
        np.testing.assert_allclose(fmu[key], native[key], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x_fmu, x_native, rtol=0, atol=1e-12)
