"""The pipeline scenes (seed sec. 4.2): each builds, with the pipe clear of water and sand, and the
paddle and fluid as its only components."""
import warnings
from pathlib import Path

import numpy as np
import pytest

from coupling.cosim import load_cosim

SCENES = Path(__file__).resolve().parents[1] / "scenes"


@pytest.mark.parametrize("name, dx, periods", [("pipeline_long", 0.05, 25), ("pipeline_short", 0.05, 25),
                                               ("pipeline_long_coarse", 0.1, 4), ("pipeline_short_coarse", 0.1, 5)])
def test_pipeline_scene_builds(name, dx, periods):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the seed's wavelengths do not fit (NOTES.md item 3)
        cosim = load_cosim(SCENES / f"{name}.toml")
    assert sorted(cosim.components) == ["fluid", "paddle"]
    solver = cosim.components["fluid"].solver
    assert solver.scene.dx == dx
    wave = cosim.components["paddle"].wave
    assert cosim.end_time == pytest.approx(periods * wave.period)
    p = solver.particles
    fluid = p.group < 0
    r = np.hypot(p.pos[fluid, 0] - 20.0, p.pos[fluid, 1] - 0.45)
    assert r.min() >= 0.6 + 0.5 * dx - 1e-9  # nothing inside the pipe or touching it
    sand = fluid & (p.mat == solver.scene.material_index("sand"))
    # the bed is 0.6 m thick and 40 m long, less the trench under the pipe
    assert sand.sum() * dx ** 2 == pytest.approx(40 * 0.6 - 0.11, rel=0.01)
    pipe = p.group == solver.group_index("pipe")
    assert np.hypot(p.pos[pipe, 0] - 20.0, p.pos[pipe, 1] - 0.45).max() < 0.6
