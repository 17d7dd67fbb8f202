"""Cell-linked neighbour search (sph_core.neighbours) against brute force.

The sweep must find exactly the pairs closer than h that a brute-force distance test
finds, for particles inside the grid box, outside it (clamped keys) and in sparse sets
with many empty cells; counting_sort must be a stable sort with consistent cell_start.
"""
import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.spatial import cKDTree

from sph_core.neighbours import (
    PAIR_SLACK,
    cell_keys,
    count_neighbours,
    counting_sort,
    fill_pairs,
    fluid_prefix,
    gather_rows,
    is_sorted,
    make_grid,
    PHASES,
    pair_offsets,
    spread_order,
    sweep_chunks,
)


def pad3(p):
    out = np.zeros((p.shape[0], 3))
    out[:, : p.shape[1]] = p
    return out


def brute_counts(pos, h):
    """Particles within h (strictly) of each particle, itself included, in the same
    floating-point order as the sweep: dx*dx + dy*dy + dz*dz < h*h."""
    d = pos[:, None, :] - pos[None, :, :]
    r2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]
    return (r2 < h * h).sum(axis=1)


SPLITS = (1, 4)  # cells along x of h, and of h / 4 (the solver's)


def sweep(pos, lower, upper, h, split=1):
    """keys -> counting sort -> reorder -> count, as the solver does; counts returned in
    the original particle order, with the sorted keys, order and cell_start."""
    g = make_grid(lower, upper, h, split)
    n_cells = g.nx * g.ny * g.nz
    n = pos.shape[0]
    keys = np.zeros(n, np.int64)
    cell_keys(pos, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, keys)
    order = np.zeros(n, np.int64)
    cell_start = np.zeros(n_cells + 1, np.int64)
    counting_sort(keys, n_cells, order, cell_start)
    spos = np.empty_like(pos)
    gather_rows(pos, order, spos)
    skeys = np.empty_like(keys)
    gather_rows(keys, order, skeys)
    counts = np.zeros(n, np.int64)
    count_neighbours(spos, skeys, cell_start, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, h, counts)
    back = np.empty_like(counts)
    back[order] = counts
    return back, keys, skeys, order, cell_start, g


def check_sort(keys, skeys, order, cell_start, n_cells):
    n = keys.size
    assert np.array_equal(np.sort(order), np.arange(n))  # a permutation
    assert np.array_equal(skeys, keys[order])
    assert is_sorted(skeys)
    # stable: within one key the old indices stay in increasing order
    assert np.array_equal(order, np.argsort(keys, kind="stable"))
    assert cell_start[0] == 0 and cell_start[-1] == n
    assert np.all(np.diff(cell_start) >= 0)
    assert np.array_equal(np.diff(cell_start), np.bincount(keys, minlength=n_cells))
    for c in np.flatnonzero(np.diff(cell_start)):
        assert np.all(skeys[cell_start[c]:cell_start[c + 1]] == c)


@pytest.mark.parametrize("split", SPLITS)
@pytest.mark.parametrize("dim", (2, 3))
@pytest.mark.parametrize("seed", range(3))
def test_sweep_counts_equal_kdtree_counts(dim, seed, split):
    rng = np.random.default_rng(seed)
    h = 0.12
    lower, upper = np.zeros(dim), np.array([1.0, 0.7, 0.5][:dim])
    n = 1500 if dim == 2 else 2500
    # a tenth of the particles outside the grid box, up to 3 h beyond every face
    p = rng.uniform(lower, upper, (n, dim))
    out = rng.random(n) < 0.1
    p[out] = rng.uniform(lower - 3 * h, upper + 3 * h, (out.sum(), dim))
    # and some in exact contact (duplicates) and at distance just under / over h
    p[:20] = p[20:40]
    p[40:60] = p[60:80] + np.array([h * (1 - 1e-9)] + [0.0] * (dim - 1))
    p[80:100] = p[100:120] + np.array([h * (1 + 1e-9)] + [0.0] * (dim - 1))
    pos = pad3(p)
    counts, keys, skeys, order, cell_start, g = sweep(pos, lower, upper, h, split)
    check_sort(keys, skeys, order, cell_start, g.nx * g.ny * g.nz)
    assert np.array_equal(counts, brute_counts(pos, h))
    # cKDTree counts pairs at r <= h; no pair sits at exactly h here, so they agree too
    tree = cKDTree(pos)
    kd = np.array([len(x) for x in tree.query_ball_point(pos, h)])
    assert np.array_equal(counts, kd)
    assert counts.min() >= 1 and counts.max() > 5  # not a vacuous comparison


@pytest.mark.parametrize("split", SPLITS)
@pytest.mark.parametrize("dim", (2, 3))
def test_clustered_particles_far_outside_and_empty_cells(dim, split):
    """Two tight clusters, one far outside the box on the high side and one beyond the
    low corner: all their keys clamp to edge cells; most cells are empty."""
    rng = np.random.default_rng(7)
    h = 0.05
    lower, upper = np.zeros(dim), np.ones(dim)
    a = rng.normal(0.0, 0.6 * h, (300, dim)) + 5.0  # far beyond the upper corner
    b = rng.normal(0.0, 0.6 * h, (300, dim)) - 2.0  # beyond the lower corner
    c = rng.normal(0.0, 0.6 * h, (300, dim)) + 0.5  # inside
    edge = np.column_stack([rng.uniform(0, 1, 300)] + [np.full(300, 1.0 + 0.3 * h)] * (dim - 1))
    pos = pad3(np.concatenate([a, b, c, edge]))
    counts, keys, skeys, order, cell_start, g = sweep(pos, lower, upper, h, split)
    n_cells = g.nx * g.ny * g.nz
    check_sort(keys, skeys, order, cell_start, n_cells)
    assert np.count_nonzero(np.diff(cell_start)) < n_cells // 4  # mostly empty cells
    assert np.all(keys[:300] == n_cells - 1)  # clamped to the last cell
    assert np.all(keys[300:600] == 0)  # clamped to the first cell
    assert np.array_equal(counts, brute_counts(pos, h))
    # the clusters are dense: the far cluster's particles see many neighbours
    assert np.median(counts[:300]) > 20


def test_grid_shape_and_keys_of_known_points():
    assert make_grid([0.0, 0.0], [1.0, 0.45], 0.1, 4)[2:5] == (40, 5, 1)
    g = make_grid([0.0, 0.0], [1.0, 0.45], 0.1)
    assert (g.nx, g.ny, g.nz) == (10, 5, 1)
    assert g.cell == pytest.approx(0.1, rel=1e-8)
    g3 = make_grid([-1.0, 0.0, 2.0], [1.0, 0.25, 2.31], 0.1)
    assert (g3.nx, g3.ny, g3.nz) == (20, 3, 4)
    pts = pad3(np.array([[0.05, 0.05], [0.95, 0.05], [0.05, 0.41], [0.55, 0.25],
                         [-3.0, -3.0], [7.0, 0.25], [0.15, 9.0]]))
    keys = np.zeros(len(pts), np.int64)
    cell_keys(pts, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, keys)
    # key = cx + nx * cy, clamped to [0, nx-1] x [0, ny-1]
    assert keys.tolist() == [0, 9, 40, 25, 0, 9 + 10 * 2, 1 + 10 * 4]


def test_counting_sort_is_stable_with_repeated_keys():
    keys = np.array([3, 1, 3, 0, 1, 3, 0, 5, 1], np.int64)
    order = np.zeros(keys.size, np.int64)
    cell_start = np.zeros(7, np.int64)
    counting_sort(keys, 6, order, cell_start)
    assert order.tolist() == [3, 6, 1, 4, 8, 0, 2, 5, 7]
    assert cell_start.tolist() == [0, 2, 5, 5, 8, 8, 9]
    # a second sort over dirty work arrays gives the same answer (cell_start is reset)
    counting_sort(keys, 6, order, cell_start)
    assert cell_start.tolist() == [0, 2, 5, 5, 8, 8, 9]


@st.composite
def point_sets(draw):
    dim = draw(st.sampled_from((2, 3)))
    n = draw(st.integers(1, 120))
    h = draw(st.floats(0.05, 0.6))
    # coordinates over a range wider than the box [0, 1]^dim, so some fall outside
    coords = draw(hnp.arrays(np.float64, (n, dim),
                             elements=st.floats(-0.8, 1.8, allow_nan=False, width=64)))
    # sometimes snap to a coarse lattice to make exact duplicates and cell-edge points
    if draw(st.booleans()):
        coords = np.round(coords / (h / 2)) * (h / 2)
    return dim, h, coords


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(point_sets(), st.sampled_from(SPLITS))
def test_sweep_equals_brute_force_for_any_point_set(case, split):
    dim, h, coords = case
    pos = pad3(coords)
    lower, upper = np.zeros(dim), np.ones(dim)
    counts, keys, skeys, order, cell_start, g = sweep(pos, lower, upper, h, split)
    check_sort(keys, skeys, order, cell_start, g.nx * g.ny * g.nz)
    assert np.array_equal(counts, brute_counts(pos, h))


@pytest.mark.parametrize("split", SPLITS)
def test_pair_just_inside_h_across_two_cell_edges_is_found(split):
    h = 0.38569165153513546
    x_i, x_j = 1.5427666061405416, 1.928458257675677  # x_i just below 4 h, x_j just below 5 h
    assert (x_j - x_i) ** 2 < h * h  # within the support as the sweep itself tests it
    pos = pad3(np.array([[x_i, 0.1], [x_j, 0.1]]))
    counts, keys, *_ = sweep(pos, [0.0, 0.0], [40 * h, 2 * h], h, split)
    assert brute_counts(pos, h).tolist() == [2, 2]
    assert counts.tolist() == [2, 2]


def neighbour_lists(pos, lower, upper, h, three_d, counts_before=None, movable=None, split=1, listed=None):
    """keys -> counting sort -> fill_pairs without reordering the particles (as the solver
    does between reorderings): the lists as sets, and how many lists overflowed the first time.
    With movable, wall particles (not movable) list only movable neighbours; with listed, only
    particles [0, listed) get lists."""
    g = make_grid(lower, upper, h, split)
    n = pos.shape[0]
    keys = np.zeros(n, np.int32)
    cell_keys(pos, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, keys)
    order = np.zeros(n, np.int32)
    cell_start = np.zeros(g.nx * g.ny * g.nz + 1, np.int64)
    counting_sort(keys, g.nx * g.ny * g.nz, order, cell_start)
    count = np.zeros(n, np.int32) if counts_before is None else counts_before.astype(np.int32)
    start = np.zeros(n + 1, np.int64)
    first = None
    fluid_before = None
    if movable is not None:
        fluid_before = np.zeros(n + 1, np.int32)
        fluid_prefix(order, movable, fluid_before)
    flags = np.ones(n, bool) if movable is None else movable
    threads = numba.get_num_threads()
    chunk, owner = sweep_chunks(keys, order, cell_start, g.nx, g.ny, g.nz, g.split, count, threads)
    while True:
        pair_offsets(count, PAIR_SLACK[3 if three_d else 2], start)
        pairs = np.full(start[-1], -1, np.int32)
        overflow = fill_pairs(pos, keys, order, cell_start, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, three_d, h,
                              flags, fluid_before, chunk, owner, threads, n if listed is None else listed, start,
                              pairs, count)
        first = overflow if first is None else first
        if overflow == 0:
            break
    return [set(pairs[start[i]:start[i] + count[i]].tolist()) for i in range(n)], count, first


@pytest.mark.parametrize("split", SPLITS)
@pytest.mark.parametrize("dim", (2, 3))
def test_neighbour_lists_are_the_brute_force_pairs_without_self(dim, split):
    """Every list holds exactly the other particles closer than h (r^2 < h^2 as the passes
    compute it) and not on top of it (r = 0: the kernel gradient is zero there and r_ij / r
    would be 0 / 0), for shuffled particles (not in cell order), particles outside the grid box
    and exact duplicates; a first search from empty counts overflows and is redone."""
    rng = np.random.default_rng(11)
    h = 0.1
    lower, upper = np.zeros(dim), np.ones(dim)
    n = 1200 if dim == 2 else 2500
    p = rng.uniform(-0.2, 1.2, (n, dim))
    p[:30] = p[30:60]  # duplicates: at r = 0, not neighbours of each other
    pos = pad3(p)
    lists, count, overflow = neighbour_lists(pos, lower, upper, h, True if dim == 3 else None, split=split)
    d = pos[:, None, :] - pos[None, :, :]
    r2 = (d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]) + d[..., 2] * d[..., 2]
    near = (r2 < h * h) & (r2 > 0.0)
    assert overflow > 0  # empty counts: every list with a neighbour overflowed at first
    for i in range(n):
        assert lists[i] == set(np.flatnonzero(near[i]).tolist())
    assert np.array_equal(count, near.sum(axis=1))
    assert all(k + 30 not in lists[k] and k not in lists[k + 30] for k in range(30)) and count.max() > 3


@pytest.mark.parametrize("split", SPLITS)
@pytest.mark.parametrize("dim", (2, 3))
def test_wall_lists_hold_only_the_fluid_and_fluid_lists_everything(dim, split):
    """With fluid_before, a wall particle's list is exactly its movable neighbours (walls far
    from all fluid: empty), a fluid particle's list still every neighbour."""
    rng = np.random.default_rng(5)
    h = 0.1
    n = 1500 if dim == 2 else 3000
    p = rng.uniform(0.0, 1.0, (n, dim))
    movable = p[:, 0] < 0.4  # fluid on the left, walls elsewhere: many walls without fluid
    pos = pad3(p)
    lists, count, _ = neighbour_lists(pos, np.zeros(dim), np.ones(dim), h, True if dim == 3 else None,
                                      movable=movable, split=split)
    r2 = np.sum((pos[:, None, :] - pos[None, :, :]) ** 2, axis=2)
    near = (r2 < h * h) & (r2 > 0.0)
    for i in range(n):
        expect = near[i] if movable[i] else near[i] & movable
        assert lists[i] == set(np.flatnonzero(expect).tolist())
    far_walls = ~movable & (p[:, 0] > 0.4 + h)
    assert far_walls.sum() > 100 and count[far_walls].max() == 0
    assert (count[~movable & (p[:, 0] < 0.4 + 0.5 * h)] > 0).mean() > 0.9  # walls at the fluid do list it


@pytest.mark.parametrize("dim", (2, 3))
def test_lists_only_for_the_listed_particles_hold_the_others_too(dim):
    """On an MPI rank only the owned particles [0, listed) get lists; they hold their ghost
    neighbours (particles from listed on) as well, and the ghosts' lists stay empty."""
    rng = np.random.default_rng(8)
    h, n, listed = 0.1, 1500 if dim == 2 else 2500, 1000
    pos = pad3(rng.uniform(0.0, 1.0, (n, dim)))
    lists, count, _ = neighbour_lists(pos, np.zeros(dim), np.ones(dim), h, True if dim == 3 else None,
                                      listed=listed)
    r2 = np.sum((pos[:, None, :] - pos[None, :, :]) ** 2, axis=2)
    near = (r2 < h * h) & (r2 > 0.0)
    for i in range(listed):
        assert lists[i] == set(np.flatnonzero(near[i]).tolist())
    assert count[listed:].max() == 0 and near[:listed, listed:].sum() > 100


@pytest.mark.parametrize("split", SPLITS)
@pytest.mark.parametrize("dim", (2, 3))
def test_sweep_chunks_keep_each_pair_within_one_round(dim, split):
    """The half sweep writes a pair from the lower sorted slot's chunk into both lists: the
    higher slot must lie fewer than PHASES chunks on, so that the chunks of one round (c mod
    PHASES) never write one list from two threads. Checked for every pair of a shuffled set
    with particles outside the box, where the chunks are short enough to matter."""
    rng = np.random.default_rng(4)
    h = 0.1
    n = 1500 if dim == 2 else 3000
    p = rng.uniform(-0.3, 1.3, (n, dim))
    g = make_grid(np.zeros(dim), np.ones(dim), h, split)
    pos = pad3(p)
    keys = np.zeros(n, np.int32)
    cell_keys(pos, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, keys)
    order = np.zeros(n, np.int32)
    cell_start = np.zeros(g.nx * g.ny * g.nz + 1, np.int64)
    counting_sort(keys, g.nx * g.ny * g.nz, order, cell_start)
    chunk, owner = sweep_chunks(keys, order, cell_start, g.nx, g.ny, g.nz, g.split, np.zeros(n, np.int32), 2)
    assert set(owner.tolist()) == {0, 1}
    assert chunk[0] == 0 and chunk[-1] == n and np.all(np.diff(chunk) > 0) and chunk.size - 1 >= 2 * PHASES
    slot = np.empty(n, np.int64)
    slot[order] = np.arange(n)
    a, b = cKDTree(pos).query_pairs(h, output_type="ndarray").T
    lo, hi = np.minimum(slot[a], slot[b]), np.maximum(slot[a], slot[b])
    gap = np.searchsorted(chunk, hi, side="right") - np.searchsorted(chunk, lo, side="right")
    assert gap.max() < PHASES and gap.max() >= 1


@pytest.mark.parametrize("n", (1, 63, 64, 65, 640, 6401, 20_000, 100_003))
def test_spread_order_is_a_permutation_whose_halves_sample_the_whole_range(n):
    spread = np.zeros(n, np.int32)
    spread_order(n, spread)
    assert np.array_equal(np.sort(spread), np.arange(n))
    if n >= 20_000:  # each thread's half of the loop holds about half of each fifth of the range
        for half in (spread[: n // 2], spread[n // 2:]):
            share = np.bincount(half * 5 // n, minlength=5) / (n / 5)
            assert np.all(np.abs(share - 0.5) < 0.1)


def test_neighbour_lists_sized_by_last_counts_fill_in_one_sweep():
    rng = np.random.default_rng(3)
    pos = pad3(rng.uniform(0.0, 1.0, (800, 2)))
    lists, count, _ = neighbour_lists(pos, [0.0, 0.0], [1.0, 1.0], 0.1, None)
    moved = pos + pad3(rng.normal(0.0, 0.0005, (800, 2)))  # a small step: counts change by a few
    lists2, count2, overflow = neighbour_lists(moved, [0.0, 0.0], [1.0, 1.0], 0.1, None, counts_before=count)
    assert overflow == 0
    assert not np.array_equal(count, count2)  # the lists did change
    assert all(lists2[i] == set(np.flatnonzero(np.sum((moved - moved[i]) ** 2, axis=1) < 0.01).tolist()) - {i}
               for i in range(800))


def test_lists_with_a_skin_hold_every_pair_within_h_until_they_are_built_again():
    """[scene] skin: lists reach (1 + skin) h and are kept until a particle has moved half the
    skin; at every step in between each fluid particle's list still holds every particle within
    h of it (brute force), and a wall's every fluid particle within h."""
    from sph_core.cases import dambreak_dict
    from sph_core.scene import scene_from_dict
    from sph_core.solver import Solver

    d = dambreak_dict(0.005, {"gravity": {}, "viscosity": {}, "xsph": {}})
    d["scene"]["skin"] = 0.2
    s = Solver(scene_from_dict(d, "skin"))
    seen = {"builds": 0, "steps": 0, "built": s.neighbours.pos_built.copy()}

    def check(s):
        seen["steps"] += 1
        seen["builds"] += not np.array_equal(s.neighbours.pos_built, seen["built"])  # rebuilt: new positions
        seen["built"] = s.neighbours.pos_built.copy()
        if seen["steps"] % 10:
            return
        p = s.particles
        pairs = cKDTree(p.pos).query_pairs(s.h * (1 - 1e-9), output_type="ndarray")
        pairs = np.concatenate([pairs, pairs[:, ::-1]])
        pairs = pairs[p.movable[pairs[:, 0]] | p.movable[pairs[:, 1]]]  # (a wall lists only the fluid)
        owner = np.repeat(np.arange(p.n), s.neighbours.pair_count)
        slots = np.concatenate([np.arange(a, a + c) for a, c in zip(s.neighbours.pair_start[:-1], s.neighbours.pair_count)])
        listed = owner.astype(np.int64) * p.n + s.neighbours.pairs[slots]
        assert np.isin(pairs[:, 0].astype(np.int64) * p.n + pairs[:, 1], listed).all()

    s.advance_to(0.2, on_step=check)
    assert 0.05 < seen["builds"] / seen["steps"] < 0.3  # built at 14 % of the steps


def test_a_skin_changes_a_run_only_by_round_off():
    from sph_core.cases import dambreak_dict
    from sph_core.scene import scene_from_dict
    from sph_core.solver import Solver

    runs = []
    for skin in (0.0, 0.1):
        d = dambreak_dict(0.005, {"gravity": {}, "viscosity": {}, "xsph": {}})
        d["scene"]["skin"] = skin
        s = Solver(scene_from_dict(d, "skin"))
        s.advance_to(0.05)
        p = s.particles
        order = np.argsort(p.ids)
        runs.append((s.steps, p.pos[order], p.vel[order]))
    assert runs[0][0] == runs[1][0]
    assert np.abs(runs[0][1] - runs[1][1]).max() < 1e-9 and np.abs(runs[0][2] - runs[1][2]).max() < 1e-7


@pytest.mark.parametrize("dim, most", ((2, 0.8), (3, 0.8)))
def test_cells_split_along_x_cut_the_candidates_the_sweep_tests(dim, most):
    """A lattice of spacing h / 2.4 (the solver's): rows clipped to cells of h / 4 along x test
    at most `most` of the candidates of whole cells of h (the dam breaks: 0.71 in 2D and 3D), and
    find the same neighbours."""
    from sph_core.profile import candidate_count

    h = 0.1
    side = 12 if dim == 3 else 40
    axes = [np.arange(side) * h / 2.4] * dim
    pos = pad3(np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim) + 1e-3)
    lower, upper = np.zeros(dim), np.full(dim, side * h / 2.4 + 0.01)
    tested = {}
    for split in SPLITS:
        counts, keys, skeys, order, cell_start, g = sweep(pos, lower, upper, h, split)
        spos = pos[order]
        tested[split] = candidate_count(spos, skeys, cell_start, g.origin, g.cell, g.split, g.nx, g.ny, g.nz, h)
        assert np.array_equal(counts, brute_counts(pos, h))
    assert tested[4] < most * tested[1]
