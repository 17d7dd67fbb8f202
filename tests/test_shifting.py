"""Particle shifting (sph_core/physics/shifting/fickian.py).

Facts checked:
- shifting evens out a disordered block of fluid in a tank: the spread of the distance to the
  nearest neighbour halves within 60 shifts, and no particle comes closer to a wall;
- a free surface is not spread: particles with a cut-off kernel are not moved;
- the shift is off unless the scene names it, and a non-positive coefficient is a scene error.
"""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from sph_core.physics.shifting.fickian import SURFACE, apply_shift, shift_pass
from sph_core.scene import scene_from_dict
from sph_core.schema import SceneError
from sph_core.solver import Solver

DX = 0.02


def scene(effects=None):
    a = 10 * DX
    return {
        "scene": {"name": "shift", "dim": 2, "dx": DX, "end_time": 0.1},
        "domain": {"min": [-0.1, -0.1], "max": [a + 0.1, 2 * a + 0.1]},
        "sound": {"v_max": 1.0},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3}],
        "blocks": [{"kind": "box", "material": "water", "min": [0.0, 0.0], "max": [a, a]},
                   {"kind": "tank", "material": "water", "wall": "tank", "min": [0.0, 0.0], "max": [a, 2 * a]}],
        "effects": {"shifting": {}} if effects is None else effects,
    }


def nearest_spread(pos):
    d, _ = cKDTree(pos).query(pos, k=2)
    return d[:, 1].std() / DX


def jittered(seed):
    """The scene's solver with its fluid particles moved up to 0.2 dx off the lattice."""
    s = Solver(scene_from_dict(scene(), "shift.toml"))
    p = s.particles
    f = p.movable
    p.pos[f, :2] += np.random.default_rng(seed).uniform(-0.2 * DX, 0.2 * DX, (int(f.sum()), 2))
    s.sort()
    return s


def shift_once(s, dt):
    p = s.particles
    s.sort()
    shift_pass(s.arrays(), p.vel, s.pair_lists(), s.kernel, s.fx.shifting, dt, s.fields.acc, s.fields.shift_dv)
    apply_shift(p.pos, p.vel, s.fields.acc, s.fields.shift_dv, p.movable)
    return s.fields.acc[p.movable, :2].copy()


def test_shifting_evens_out_a_disordered_block_and_keeps_off_the_walls():
    s = jittered(1)
    p = s.particles
    inside = p.movable & (p.pos[:, 1] < 7 * DX)  # below the free surface's layers
    before = nearest_spread(p.pos[inside, :2])
    wall_gap = lambda: np.min(cKDTree(p.pos[~p.movable, :2]).query(p.pos[p.movable, :2])[0])  # noqa: E731
    gap0 = wall_gap()
    for _ in range(60):
        shift_once(s, 0.02 * DX)  # dt of a step at c = 10 v_max, CFL-like
        p = s.particles
    inside = p.movable & (p.pos[:, 1] < 7 * DX)
    after = nearest_spread(p.pos[inside, :2])
    assert after < 0.5 * before
    assert wall_gap() >= 0.95 * min(gap0, 0.5 * DX)


def test_free_surface_particles_are_not_shifted():
    s = Solver(scene_from_dict(scene(), "shift.toml"))
    p = s.particles
    top = p.movable & (p.pos[:, 1] > 9 * DX)  # the top row: half its kernel is empty
    p.pos[top, 0] += 0.3 * DX  # out of line: they would be pulled back if they were shifted
    shift = shift_once(s, 0.02 * DX)
    p = s.particles
    x = p.pos[:, 0]
    top = p.movable & (p.pos[:, 1] > 9 * DX) & (x > s.h) & (x < 10 * DX - s.h)  # clear of the side walls
    assert top.sum() >= 4 and not s.fields.acc[top].any()
    assert np.abs(shift).max() > 0.0  # the fluid below is shifted
    assert SURFACE < 1.0


def test_shifting_is_off_unless_named_and_its_coefficient_must_be_positive():
    off = Solver(scene_from_dict(scene({}), "shift.toml"))
    assert off.fx.shifting is None and off.fields.shift_dv.size == 0  # nothing computed, nothing allocated
    with pytest.raises(SceneError) as err:
        scene_from_dict(scene({"shifting": {"coefficient": 0.0}}), "shift.toml")
    assert "shift.toml" in str(err.value) and "effects.shifting.coefficient" in str(err.value)


def test_a_shifted_particle_takes_the_velocity_of_the_flow_where_it_lands():
    s = jittered(2)
    p = s.particles
    omega, centre = 3.0, np.array([5 * DX, 5 * DX])
    rigid = lambda x: omega * np.stack([-(x[:, 1] - centre[1]), x[:, 0] - centre[0]], axis=1)  # noqa: E731
    p.vel[:, :2] = rigid(p.pos[:, :2])  # walls included: the field the gradient sees
    shift = shift_once(s, 0.2 * DX)
    p = s.particles
    x = p.pos[:, 0]
    inner = p.movable & (x > s.h) & (x < 10 * DX - s.h) & (p.pos[:, 1] > s.h) & (p.pos[:, 1] < 7 * DX)
    moved = np.hypot(s.fields.acc[inner, 0], s.fields.acc[inner, 1])
    assert moved.mean() > 0.01 * DX
    miss = np.hypot(*(p.vel[inner, :2] - rigid(p.pos[inner, :2])).T)
    # without the velocity it takes along, the miss would be omega |dr|
    assert np.all(miss < 0.2 * omega * moved + 1e-12)
    assert shift.shape[1] == 2
