"""Wall stress extrapolated from the fluid (sph_core/physics/wall_stress/extrapolated.py).

Facts checked:
- the stress gradient of a fluid particle next to a wall, from its fluid neighbours only, is
  exact for a linear stress field on a disordered lattice (2D and 3D);
- on Couette case 2's exact profile the first fluid ring at the fixed inner cylinder feels
  under a tenth of the viscous scale nu v / dx^2 in spurious tangential acceleration with the
  extrapolated wall stress, against over a quarter with the Shepard mean;
- a wall takes the reaction of the viscous force it exerts: the fluid's and the walls' forces
  sum to zero.
"""
import numpy as np
import pytest

from coupling.validation import couette
from sph_core.scene import scene_from_dict
from sph_core.schema import SceneError
from sph_core.solver import Solver

DX = 0.02


def box_in_tank(dim, seed=0, wall_stress="extrapolated"):
    n = 6
    a = n * DX
    s = Solver(scene_from_dict({
        "scene": {"name": "ws", "dim": dim, "dx": DX, "end_time": 0.1},
        "domain": {"min": [-0.2] * dim, "max": [a + 0.2] * dim},
        "sound": {"v_max": 1.0},
        "boundary": {"wall_stress": wall_stress},
        "materials": [{"name": "oil", "rho0": 1000.0, "viscosity": 1.0}],
        "blocks": [{"kind": "box", "material": "oil", "min": [0.0] * dim, "max": [a] * dim},
                   {"kind": "tank", "material": "oil", "wall": "tank", "min": [0.0] * dim,
                    "max": [a] * (dim - 1) + [a + 3 * DX]}],
        "effects": {"viscosity": {}},
    }, "box.toml"))
    p = s.particles
    rng = np.random.default_rng(seed)
    f = p.movable
    p.pos[f, :dim] += rng.uniform(-0.2 * DX, 0.2 * DX, (int(f.sum()), dim))
    s.sort()
    return s


@pytest.mark.parametrize("dim", [2, 3])
def test_stress_gradient_next_to_a_wall_is_exact_for_a_linear_field(dim):
    from sph_core.physics.wall_stress.extrapolated import stress_gradient_pass

    s = box_in_tank(dim)
    p = s.particles
    slope = np.arange(18, dtype=float).reshape(6, 3) * 10.0 + 3.0  # d tau_c / d x_a
    if dim == 2:
        slope[:, 2] = 0.0
    tau = 50.0 + p.pos @ slope.T  # (n, 6), linear in x
    s.fields.tau_rho2[:] = tau / (p.rho ** 2)[:, None]
    stress_gradient_pass(s.arrays(), s.pair_lists(), s.kernel, s.fields.bundle())
    start, count, pairs, _ = s.pair_lists()
    near = np.array([p.movable[i] and not p.movable[pairs[start[i]:start[i] + count[i]]].all()
                     for i in range(p.n)])
    got = s.fields.stress_grad[near].reshape(-1, 6, 3)
    used = np.abs(got).sum(axis=(1, 2)) > 0
    assert used.mean() > 0.8  # the gradient is skipped only where the fluid is too thin
    comps = [0, 1, 2, 3] if dim == 2 else list(range(6))
    exact = np.broadcast_to(slope, got.shape)[:, comps, :dim]
    np.testing.assert_allclose(got[used][:, comps, :dim], exact[used], rtol=1e-9, atol=1e-6)
    assert not s.fields.stress_grad[~near].any()  # fluid away from walls, and walls, carry none


def first_ring_acceleration(wall_stress):
    d = couette.scene_dict(0.0, 10.0)
    d["boundary"] = {"wall_stress": wall_stress}
    s = Solver(scene_from_dict(d, "couette"))
    p = s.particles
    f = p.movable
    r = np.hypot(p.pos[:, 0], p.pos[:, 1])
    v = couette.analytic(r, 0.0, 10.0)
    p.vel[f, 0] = -v[f] * p.pos[f, 1] / r[f]
    p.vel[f, 1] = v[f] * p.pos[f, 0] / r[f]
    s._rates()
    s._acceleration()
    a_phi = (p.pos[:, 0] * s.fields.acc[:, 1] - p.pos[:, 1] * s.fields.acc[:, 0]) / r
    ring = f & (r < couette.R1 + couette.DX)
    nu = couette.MU / 1000.0
    scale = nu * v[ring].mean() / couette.DX ** 2  # the viscous scale there: about 400 m/s^2
    return a_phi[ring].mean() / scale


def test_extrapolated_wall_stress_holds_the_fluid_at_a_convex_wall():
    mean = first_ring_acceleration("mean")
    extrapolated = first_ring_acceleration("extrapolated")
    assert mean > 0.25  # the Shepard mean samples the stress too far out: slip
    assert abs(extrapolated) < 0.1


def test_walls_take_the_reaction_of_the_extrapolated_stress():
    s = box_in_tank(2, seed=3)
    s.want_force("tank")
    p = s.particles
    rng = np.random.default_rng(4)
    p.vel[p.movable, :2] = rng.normal(0.0, 0.5, (int(p.movable.sum()), 2))
    s._rates()
    s._acceleration()
    total = (p.mass[:, None] * s.fields.acc[:, :2]).sum(axis=0)
    scale = np.abs(p.mass[:, None] * s.fields.acc[:, :2]).sum(axis=0)
    assert np.all(np.abs(total) < 1e-9 * scale)


@pytest.mark.parametrize("boundary, shown", [
    ({"wall_stress": "linear"}, "'linear'"),
    ({"walls": "dynamic", "wall_stress": "extrapolated"}, 'needs walls = "generalised"'),
])
def test_bad_wall_stress_is_a_scene_error(boundary, shown):
    d = couette.scene_dict(0.0, 10.0)
    d["boundary"] = boundary
    with pytest.raises(SceneError) as err:
        scene_from_dict(d, "couette.toml")
    assert "couette.toml" in str(err.value) and "wall_stress" in str(err.value) and shown in str(err.value)


def test_extrapolated_wall_stress_without_viscosity_is_a_scene_error():
    d = couette.scene_dict(0.0, 10.0)
    del d["effects"]["viscosity"]
    with pytest.raises(SceneError) as err:
        scene_from_dict(d, "couette.toml")
    assert "couette.toml: boundary.wall_stress = 'extrapolated': needs [effects.viscosity]" in str(err.value)


def test_mean_wall_stress_allocates_no_gradient():
    s = box_in_tank(2, wall_stress="mean")
    assert s.fields.stress_grad.size == 0
    assert box_in_tank(2).fields.stress_grad.shape == (s.particles.n, 18)
