"""The 3D sand column case (coupling/validation/sand_column.py): its read-outs on synthetic deposits,
and a coarse run of the collapse through the whole case."""
import json
import math

import numpy as np
import pytest

from coupling.validation import sand_column
from coupling.validation.granular_collapse import flank_angle
from tests.test_validation_coarse import needs_reference


def lattice_cone(angle_deg: float, height: float, dx: float) -> np.ndarray:
    """Particle centres of a cone z <= height - r tan(angle) on the floor z = 0."""
    r_max = height / math.tan(math.radians(angle_deg))
    ax = np.arange(-r_max, r_max + dx, dx) + 0.5 * dx
    x, y, z = np.meshgrid(ax, ax, np.arange(0.5 * dx, height, dx), indexing="ij")
    keep = z + 0.5 * dx <= height - np.hypot(x, y) * math.tan(math.radians(angle_deg))
    return np.stack([x[keep], y[keep], z[keep]], axis=1)


@pytest.mark.parametrize("angle", [15.0, 30.0, 45.0])
def test_flank_angle_of_a_lattice_cone(angle):
    dx = 0.0025
    pos = lattice_cone(angle, 0.04, dx)
    assert flank_angle(pos[:, :2], pos[:, 2], dx) == pytest.approx(angle, abs=3.0)


def test_runouts_of_a_square_deposit():
    """A filled square of half side a: the largest radius is the corner's, the sector mean
    lies between the side's a and the corner's a sqrt(2)."""
    dx, a = 0.002, 0.05
    ax = np.arange(-a, a, dx) + 0.5 * dx
    x, y = np.meshgrid(ax, ax, indexing="ij")
    pos = np.stack([x.ravel(), y.ravel(), np.full(x.size, 0.5 * dx)], axis=1)
    corner = math.hypot(a - 0.5 * dx, a - 0.5 * dx) + 0.5 * dx
    assert sand_column.radial_front(pos, dx) == pytest.approx(corner)
    assert a < sand_column.sector_runout(pos, dx) < corner - dx


@needs_reference
def test_laws_are_read_for_the_equal_area_radius():
    law = sand_column.laws()
    assert law["lube2004_runout_high"] == pytest.approx(0.0828)
    assert law["lajeunesse2004_runout_high"] == pytest.approx(0.0992)


def test_coarse_3d_column_collapses_stably_and_spreads(tmp_path):
    """dx = 0.01 m (90 sand particles) for 0.3 s: it spreads well past its base but stays on
    the floor, with the density and floor criteria of the case."""
    r = sand_column.run(dx=0.01, out=tmp_path, progress=False, end_time=0.3)
    assert r["stable"] and r["density_deviation_max"] < 0.03
    assert 2.5 * sand_column.R0 < r["runout_m"] < sand_column.W and r["on_floor"]
    assert r["height_m"] < 0.5 * sand_column.H0  # the column has fallen
    assert sand_column.R0 < r["extent_99_m"] <= r["runout_m"] and r["edge_m"] <= r["runout_m"] + 0.01
    assert r["min_z_m"] > -0.005  # above the centres of the floor's first layer (z = -dx/2)
    saved = json.loads((tmp_path / "run_dx0.01.json").read_text())
    assert saved["steps"] == r["steps"] > 1000
    (kept,) = sand_column.load_runs(tmp_path)  # what a later --dx run's report reads back
    assert kept["runout_m"] == r["runout_m"] and kept["_pos"].shape == (r["soil_particles"], 3)
    assert kept["_front"][-1] == kept["runout_m"] and len(kept["_times"]) == len(kept["_front"])
    assert (tmp_path / "sand_column.png").stat().st_size > 10_000
