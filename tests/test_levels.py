"""The bed level (sph_core.levels) of synthetic beds: flat, sloped and with a pit, in 2D and 3D,
recovered within half a particle spacing; lone grains above the bed are not read as bed."""
import numpy as np
import pytest

from coupling.report.bed import bed_series
from sph_core.kernel import SUPPORT_PER_DX, normalisation
from sph_core.levels import level_points
from sph_core.output import write_h5

DX = 0.05


def lattice(dim, extent, top):
    """Particle centres of a regular lattice (spacing DX) over [0, extent] horizontally that lie
    below the surface z = top(x[, y]): the lattice's top is the surface rounded to the lattice."""
    axes = [np.arange(0.0, e, DX) + DX / 2 for e in extent] + [np.arange(0.0, 1.0, DX) + DX / 2]
    grid = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    return grid[grid[:, -1] < top(grid[:, :-1])]


def level(pos, points, dim, on_floor=False):
    h = SUPPORT_PER_DX * DX
    return level_points(pos, np.full(len(pos), DX ** dim), np.ones(len(pos), bool), points, dim, h,
                        normalisation(dim, h), 0.25 * DX, on_floor)


@pytest.mark.parametrize("dim", [2, 3])
def test_flat_bed_is_its_geometric_top(dim):
    pos = lattice(dim, [2.0] * (dim - 1), lambda xy: np.full(len(xy), 0.6))
    pts = np.full((5, dim - 1), 1.0)
    pts[:, 0] = np.linspace(0.5, 1.5, 5)
    assert np.abs(level(pos, pts, dim) - 0.6) .max() < 0.1 * DX


def test_sloped_bed_within_half_a_spacing():
    top = lambda x: 0.3 + 0.25 * x[:, 0]  # noqa: E731  a 1:4 slope, a staircase of cells
    pos = lattice(2, [2.0], top)
    x = np.linspace(0.4, 1.6, 25)[:, None]
    assert np.abs(level(pos, x, 2) - top(x)).max() < 0.5 * DX


@pytest.mark.parametrize("dim", [2, 3])
def test_pit_depth_within_half_a_spacing(dim):
    """A pit 0.2 m deep and 0.8 m across (6.7 kernel supports) in a bed at z = 0.6."""
    def top(xy):
        r = np.linalg.norm(xy - 1.0, axis=1)
        return np.where(r < 0.4, 0.4, 0.6)
    pos = lattice(dim, [2.0] * (dim - 1), top)
    centre, outside = np.full((1, dim - 1), 1.0), np.full((1, dim - 1), 1.0)
    outside[0, 0] = 1.7
    assert level(pos, centre, dim)[0] == pytest.approx(0.4, abs=0.5 * DX)
    assert level(pos, outside, dim)[0] == pytest.approx(0.6, abs=0.5 * DX)
    # the pit's rim is blurred over the kernel support, not more
    edge = np.full((1, dim - 1), 1.0)
    edge[0, 0] = 1.0 + 0.4 + 2.4 * DX
    assert level(pos, edge, dim)[0] == pytest.approx(0.6, abs=0.5 * DX)


@pytest.mark.parametrize("dim", [2, 3])
def test_grains_thrown_up_are_not_bed(dim):
    pos = lattice(dim, [2.0] * (dim - 1), lambda xy: np.full(len(xy), 0.5))
    pair = np.full((2, dim), 1.0)
    pair[:, -1] = [0.8, 0.8 + DX]  # two grains touching, 0.3 m above the bed
    pts = np.full((1, dim - 1), 1.0)
    assert level(np.vstack([pos, pair]), pts, dim)[0] == pytest.approx(0.5, abs=0.1 * DX)


@pytest.mark.parametrize("dim", [2, 3])
def test_a_clump_carried_above_the_bed_is_not_bed(dim):
    """A clump of 3 x 3 (x 3) grains 0.4 m above the bed: its own phi exceeds 1/2, but it is
    not connected to the bed's column."""
    pos = lattice(dim, [2.0] * (dim - 1), lambda xy: np.full(len(xy), 0.5))
    offsets = np.stack(np.meshgrid(*[np.arange(3) * DX] * dim, indexing="ij"), -1).reshape(-1, dim)
    clump = np.full(dim, 1.0) + offsets
    clump[:, -1] += -1.0 + 0.9
    pts = np.full((1, dim - 1), 1.0 + DX)
    assert level(clump, pts, dim)[0] == pytest.approx(0.9 + 2.5 * DX, abs=DX)  # a clump reads alone
    assert level(np.vstack([pos, clump]), pts, dim)[0] == pytest.approx(0.5, abs=0.1 * DX)


def test_a_clump_over_a_spot_eroded_to_the_floor_is_no_bed():
    """The bed is gone around x = 1 (a hole through to the floor); a clump hangs above it."""
    pos = lattice(2, [2.0], lambda x: np.where(np.abs(x[:, 0] - 1.0) < 0.3, 0.0, 0.5))
    clump = np.stack(np.meshgrid(1.0 + np.arange(3) * DX, 0.8 + np.arange(3) * DX, indexing="ij"), -1).reshape(-1, 2)
    both = np.vstack([pos, clump])
    assert np.isnan(level(both, np.array([[1.05]]), 2, on_floor=True)[0])
    assert level(both, np.array([[1.05]]), 2)[0] == pytest.approx(0.8 + 2.5 * DX, abs=DX)  # a free surface would
    assert level(both, np.array([[0.4]]), 2, on_floor=True)[0] == pytest.approx(0.5, abs=0.1 * DX)


def test_no_particles_near_the_line_gives_nan():
    pos = lattice(2, [1.0], lambda x: np.full(len(x), 0.5))
    assert np.isnan(level(pos, np.array([[3.0]]), 2)[0])


def write_sand_snapshots(folder, positions, rho: float, times, attrs: dict | None = None, speed: float = 0.0) -> None:
    """2D snapshots of sand particles (velocity speed x position), one per position array."""
    for k, (pos, t) in enumerate(zip(positions, times)):
        n = len(pos)
        write_h5(folder / "snapshots" / f"snap_{k:05d}.h5",
                 {"position": pos, "mass": np.full(n, rho * DX ** 2), "density": np.full(n, rho),
                  "material": np.zeros(n, np.int32), "wall_group": np.full(n, -1), "velocity": speed * pos,
                  "phase": np.full(n, 2, np.int8)},
                 {"time": float(t), "dim": 2, "dx": DX, "materials": '["sand"]', "soil_materials": '["sand"]',
                  **(attrs or {})})


def test_bed_series_from_snapshots_gives_the_scour(tmp_path):
    """Two synthetic snapshots, a flat bed then a pit: bed.h5 and the CSVs hold the pit's depth."""
    flat = lattice(2, [2.0], lambda x: np.full(len(x), 0.6))
    pit = lattice(2, [2.0], lambda x: np.where(np.abs(x[:, 0] - 1.0) < 0.4, 0.45, 0.6))
    write_sand_snapshots(tmp_path, [flat, pit], 1540.0, times=[0.0, 1.0])
    b = bed_series(tmp_path)
    x = b.axes[0]
    assert b.scour[0] == pytest.approx(0.0, abs=1e-12)
    assert b.scour[1][np.abs(x - 1.0) < 0.2] == pytest.approx(0.15, abs=0.5 * DX)
    assert np.abs(b.scour[1][np.abs(x - 1.0) > 0.7]).max() < 0.5 * DX
    rows = (tmp_path / "bed" / "bed_t00001.000.csv").read_text().splitlines()
    assert rows[0] == "x,level_m,scour_m" and len(rows) == x.size + 1
