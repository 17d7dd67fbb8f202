"""Pair passes of one step (sph_core.interactions through Solver._rates/_acceleration):
continuity (eq. 2), strain rate (eq. 7), momentum (eq. 3 with eqs. 4-5, 10), XSPH (eq. 13).

Facts checked, with gravity off and no walls:
- total momentum: sum_i m_i a_i = 0 to round-off (pair terms are antisymmetric);
- energy: eqs. 2 and 3 share one pair sum, so the power of the pair forces balances the
  internal-energy rate and the viscous dissipation exactly (to round-off),
      sum_i m_i v_i . a_i = - sum_i m_i p_i / rho_i^2 drho_i
                            - 1/2 sum_i (m_i / rho_i) mu_i eps_i : eps_i;
- a rigid rotation has zero strain rate and zero drho at interior lattice particles;
- a uniform velocity gives drho = eps = XSPH = 0 exactly; adding one changes nothing;
- a uniform expansion gives drho = -rho div v (sign of eq. 2) and no deviatoric strain;
- the passes equal a direct numpy evaluation of eqs. 2, 3, 7 and 13 over all pairs.
Angular momentum is not asserted: the eq. 7 viscous stress does not conserve it exactly.
"""
import numpy as np
import pytest

from sph_core.kernel import dw_dr_array, w_array
from sph_core.scene import scene_from_dict
from sph_core.solver import Solver

DX = 0.02
RHO0 = 1000.0


def fluid_scene(dim, n_side, viscosity=1e-3, effects=("viscosity", "xsph")):
    """A fluid box of n_side^dim particles, no walls, no gravity, [sound] v_max = 1; effects
    by name, or a dict of their tables."""
    a = n_side * DX
    return scene_from_dict({
        "scene": {"name": "pairs", "dim": dim, "dx": DX, "end_time": 0.1},
        "domain": {"min": [-0.2 * a] * dim, "max": [1.2 * a] * dim},
        "sound": {"v_max": 1.0},
        "materials": [{"name": "water", "rho0": RHO0, "viscosity": viscosity}],
        "blocks": [{"kind": "box", "material": "water", "min": [0.0] * dim, "max": [a] * dim}],
        "effects": effects if isinstance(effects, dict) else {name: {} for name in effects},
    })


def evaluate(s: Solver):
    s._rates()
    s._acceleration()


def perturbed(dim, n_side, seed, viscosity=1e-3, rho_spread=0.01, v_scale=1.0):
    """Solver on a lattice perturbed by up to 0.25 dx, random velocities and densities."""
    s = Solver(fluid_scene(dim, n_side, viscosity))
    rng = np.random.default_rng(seed)
    p = s.particles
    p.pos[:, :dim] += rng.uniform(-0.25 * DX, 0.25 * DX, (p.n, dim))
    s.sort()  # positions changed: re-key and re-sort before any pass
    p = s.particles
    p.vel[:, :dim] = rng.normal(0.0, v_scale, (p.n, dim))
    p.rho[:] = RHO0 * (1.0 + rng.uniform(-rho_spread, rho_spread, p.n))
    evaluate(s)
    return s


def interior(s: Solver, n_side, margin):
    """Particles at least `margin` from every face of the fluid box."""
    a = n_side * DX
    x = s.particles.pos[:, : s.dim]
    return np.all((x > margin) & (x < a - margin), axis=1)


def eps_norm2(strain):
    """eps : eps from the 6 stored components (xx, yy, zz, xy, xz, yz)."""
    return (strain[:, :3] ** 2).sum(axis=1) + 2.0 * (strain[:, 3:] ** 2).sum(axis=1)


# --- conservation -----------------------------------------------------------------------

@pytest.mark.parametrize("dim, n_side", [(2, 20), (3, 9)])
@pytest.mark.parametrize("seed", [0, 1])
def test_total_momentum_is_conserved_to_round_off(dim, n_side, seed):
    s = perturbed(dim, n_side, seed)
    p = s.particles
    assert s.fx.gravity is None and s.groups == [] and np.all(p.needs_acc)
    ma = p.mass[:, None] * s.fields.acc
    scale = np.abs(ma).sum()
    assert scale > 0.0
    assert np.max(np.abs(ma.sum(axis=0))) < 1e-12 * scale
    # viscosity alone (p = 0 at rho = rho0) conserves momentum too
    p.rho[:] = RHO0
    evaluate(s)
    assert np.max(np.abs(s.fields.p)) == 0.0
    ma = p.mass[:, None] * s.fields.acc
    assert np.abs(ma).sum() > 0.0
    assert np.max(np.abs(ma.sum(axis=0))) < 1e-12 * np.abs(ma).sum()


@pytest.mark.parametrize("dim, n_side", [(2, 20), (3, 9)])
def test_pair_power_balances_internal_energy_and_viscous_dissipation(dim, n_side):
    """d/dt (kinetic + internal energy) with du_i/dt = p_i / rho_i^2 drho_i equals minus
    the viscous dissipation of eq. 7, exactly: a consequence of eq. 2 and eq. 3 using the
    same pair gradient. A wrong sign or factor in eq. 2, 3 or 7 breaks it at O(1)."""
    s = perturbed(dim, n_side, seed=3, viscosity=0.5)
    p = s.particles
    kinetic = np.sum(p.mass * np.einsum("ia,ia->i", p.vel, s.fields.acc))
    internal = np.sum(p.mass * s.fields.p / p.rho**2 * s.fields.drho)
    dissipation = 0.5 * np.sum(p.mass / p.rho * s.fields.mu_eff * eps_norm2(s.fields.strain))
    assert dissipation > 0.0
    terms = np.array([kinetic, internal, dissipation])
    assert np.all(np.abs(terms) > 1e-3 * np.abs(terms).max())  # all three matter here
    assert abs(kinetic + internal + dissipation) < 1e-11 * np.abs(terms).sum()


@pytest.mark.parametrize("dim, n_side", [(2, 20), (3, 9)])
def test_viscous_power_is_minus_the_dissipation(dim, n_side):
    s = perturbed(dim, n_side, seed=4, viscosity=0.5, rho_spread=0.0)
    p = s.particles
    assert np.max(np.abs(s.fields.p)) == 0.0
    kinetic = np.sum(p.mass * np.einsum("ia,ia->i", p.vel, s.fields.acc))
    dissipation = 0.5 * np.sum(p.mass / p.rho * s.fields.mu_eff * eps_norm2(s.fields.strain))
    assert kinetic < 0.0
    assert abs(kinetic + dissipation) < 1e-11 * dissipation


@pytest.mark.parametrize("dim, n_side", [(2, 20), (3, 9)])
def test_xsph_conserves_momentum_at_uniform_density(dim, n_side):
    """sum_i m_i (m_j / rho_j) W_ij (v_j - v_i) is antisymmetric when rho is uniform."""
    s = perturbed(dim, n_side, seed=5, rho_spread=0.0)
    p = s.particles
    mdv = p.mass[:, None] * s.fields.xsph_dv
    assert np.abs(mdv).sum() > 0.0
    assert np.max(np.abs(mdv.sum(axis=0))) < 1e-12 * np.abs(mdv).sum()


# --- kinematics -------------------------------------------------------------------------

@pytest.mark.parametrize("dim, n_side, omega", [
    (2, 16, (0.0, 0.0, 3.0)),
    (3, 10, (1.0, -2.0, 0.5)),
])
def test_rigid_rotation_has_zero_strain_rate_and_density_rate(dim, n_side, omega):
    s = Solver(fluid_scene(dim, n_side))
    p = s.particles
    omega = np.asarray(omega)
    centre = np.array([0.37, -0.21, 0.13]) * (n_side * DX)
    centre[dim:] = 0.0
    p.vel[:] = np.cross(omega, p.pos - centre)
    assert np.all(p.vel[:, dim:] == 0.0)
    evaluate(s)
    inner = interior(s, n_side, s.h)
    assert inner.sum() >= (4 if dim == 3 else 16)
    w = np.linalg.norm(omega)
    assert np.max(np.abs(s.fields.strain[inner])) < 1e-10 * w
    assert np.max(np.abs(s.fields.drho[inner])) < 1e-10 * RHO0 * w
    # the check is not vacuous: near the free surface the truncated kernel shows strain
    assert np.max(np.abs(s.fields.strain[~inner])) > 1e-3 * w


def test_simple_shear_strain_rate_is_twice_the_conventional_one():
    """u = gamma y: eq. 6 gives eps_xy = gamma (twice the conventional strain rate) and
    no diagonal part; on the lattice eq. 7 gets eps_xy to the lattice-sum accuracy."""
    n_side = 16
    s = Solver(fluid_scene(2, n_side))
    p = s.particles
    gamma = 2.5
    p.vel[:] = 0.0
    p.vel[:, 0] = gamma * p.pos[:, 1]
    evaluate(s)
    inner = interior(s, n_side, s.h)
    e = s.fields.strain[inner]
    assert np.allclose(e[:, 3], gamma, rtol=0.03)
    assert np.max(np.abs(e[:, [0, 1, 2, 4, 5]])) < 1e-10 * gamma
    assert np.max(np.abs(s.fields.drho[inner])) < 1e-10 * RHO0 * gamma


@pytest.mark.parametrize("dim, n_side", [(2, 16), (3, 10)])
def test_uniform_expansion_lowers_density_and_strain_is_the_3d_deviator(dim, n_side):
    """v = alpha (x - c): drho/dt = -rho div v = -dim alpha rho (eq. 2 sign: expansion
    lowers the density) to lattice-sum accuracy. Eq. 6 removes 2/3 div v (the 3D
    deviator): zero strain in 3D; in 2D eps_xx = eps_yy = 2/3 alpha, eps_zz = -4/3 alpha."""
    s = Solver(fluid_scene(dim, n_side))
    p = s.particles
    alpha = 0.7
    centre = np.zeros(3)
    centre[:dim] = 0.5 * n_side * DX
    p.vel[:] = alpha * (p.pos - centre)
    evaluate(s)
    inner = interior(s, n_side, s.h)
    assert np.allclose(s.fields.drho[inner], -dim * alpha * RHO0, rtol=0.03)
    e = s.fields.strain[inner]
    assert np.max(np.abs(e[:, 3:])) < 1e-10 * alpha
    if dim == 3:
        assert np.max(np.abs(e)) < 1e-10 * alpha
    else:
        assert np.allclose(e[:, 0], 2.0 / 3.0 * alpha, rtol=0.03)
        assert np.max(np.abs(e[:, 1] - e[:, 0])) < 1e-10 * alpha
        assert np.max(np.abs(e[:, 2] + 2.0 * e[:, 0])) < 1e-10 * alpha


@pytest.mark.parametrize("dim, n_side", [(2, 20), (3, 9)])
def test_uniform_velocity_gives_exactly_zero_rates(dim, n_side):
    s = perturbed(dim, n_side, seed=6)
    p = s.particles
    p.vel[:] = 0.0
    p.vel[:, :dim] = np.array([0.3, -1.7, 0.9][:dim])
    evaluate(s)
    assert np.all(s.fields.drho == 0.0)
    assert np.all(s.fields.strain == 0.0)
    assert np.all(s.fields.xsph_dv == 0.0)
    assert np.all(s.fields.tau_rho2 == 0.0)


@pytest.mark.parametrize("dim, n_side", [(2, 20), (3, 9)])
def test_adding_a_uniform_velocity_changes_no_rate(dim, n_side):
    """Galilean invariance: the passes see only v_ij."""
    s = perturbed(dim, n_side, seed=7, viscosity=0.5)
    before = [a.copy() for a in (s.fields.drho, s.fields.strain, s.fields.xsph_dv, s.fields.acc)]
    u = np.zeros(3)
    u[:dim] = [5.0, -3.0, 2.0][:dim]
    s.particles.vel[:] += u
    evaluate(s)
    for a, b in zip(before, (s.fields.drho, s.fields.strain, s.fields.xsph_dv, s.fields.acc)):
        assert np.max(np.abs(b - a)) < 1e-11 * np.abs(a).max()


def test_xsph_moves_a_particle_towards_its_neighbours_velocity():
    """Eq. 13 with Monaghan's sign (NOTES.md item 4): one particle moving in fluid at
    rest gets a correction against its own velocity, eps (1 - W_ii dx^d) of it."""
    n_side = 16
    s = Solver(fluid_scene(2, n_side))
    p = s.particles
    p.vel[:] = 0.0
    inner = np.flatnonzero(interior(s, n_side, s.h))
    i = inner[len(inner) // 2]
    u = np.array([0.4, -0.2, 0.0])
    p.vel[i] = u
    evaluate(s)
    eps = s.fx.xsph.eps
    assert eps == 0.1
    # sum over j != i of (m_j / rho_j) W_ij = lattice sum of W dx^2 less the self term
    lattice_sum = np.sum(w_array(np.linalg.norm(p.pos - p.pos[i], axis=1), s.h, 2)) * DX**2
    assert lattice_sum == pytest.approx(1.0, abs=0.01)
    expected = -eps * u * (lattice_sum - s.kernel.sigma * DX**2)
    assert np.allclose(s.fields.xsph_dv[i], expected, rtol=1e-12, atol=0.0)
    # the neighbours are pulled along with it
    r = np.linalg.norm(p.pos - p.pos[i], axis=1)
    near = (r > 0) & (r < 0.5 * s.h)
    assert np.all(s.fields.xsph_dv[near] @ u > 0.0)


# --- against a direct evaluation of the equations ------------------------------------------

def direct(s: Solver):
    """eqs. 2, 7, 13 and 3 (with 4, 5, 10) by dense numpy over all pairs."""
    p, h, dim = s.particles, s.h, s.dim
    x, v, rho, m = p.pos, p.vel, p.rho, p.mass
    r_ij = x[:, None, :] - x[None, :, :]
    r = np.linalg.norm(r_ij, axis=2)
    pair = (r < h) & (r > 0.0)
    safe = np.where(pair, r, 1.0)
    dw_ij = np.where(pair, dw_dr_array(safe, h, dim) / safe, 0.0)[..., None] * r_ij
    w_ij = np.where(pair, w_array(safe, h, dim), 0.0)
    v_ij = v[:, None, :] - v[None, :, :]
    drho = np.einsum("j,ija,ija->i", m, v_ij, dw_ij)  # eq. 2
    xsph = s.fx.xsph.eps * np.einsum("j,ij,ija->ia", m / rho, w_ij, -v_ij)  # eq. 13, Monaghan
    grad = np.einsum("j,ijb,ija->iab", m, -v_ij, dw_ij) / rho[:, None, None]  # G^ab / rho
    eps = grad + grad.transpose(0, 2, 1)
    eps -= (2.0 / 3.0) * np.einsum("iaa->i", grad)[:, None, None] * np.eye(3)  # eq. 7
    e = s.eos
    pr = e.p0[p.mat] * ((rho / e.rho0[p.mat]) ** e.gamma - 1.0)  # eq. 10
    mu = np.array([mt.viscosity for mt in s.scene.materials])[p.mat]
    sig = -pr[:, None, None] * np.eye(3) + mu[:, None, None] * eps  # eqs. 4, 5
    sig_r2 = sig / rho[:, None, None] ** 2
    acc = np.einsum("j,ijab,ijb->ia", m, sig_r2[:, None] + sig_r2[None, :], dw_ij)  # eq. 3
    six = np.stack([eps[:, 0, 0], eps[:, 1, 1], eps[:, 2, 2],
                    eps[:, 0, 1], eps[:, 0, 2], eps[:, 1, 2]], axis=1)
    return drho, xsph, six, acc


@pytest.mark.parametrize("dim, n_side", [(2, 14), (3, 7)])
def test_passes_equal_direct_evaluation_of_the_equations(dim, n_side):
    s = perturbed(dim, n_side, seed=8, viscosity=0.5)
    drho, xsph, strain, acc = direct(s)
    for got, want in ((s.fields.drho, drho), (s.fields.xsph_dv, xsph), (s.fields.strain, strain), (s.fields.acc, acc)):
        assert got.shape == want.shape
        assert np.max(np.abs(got - want)) < 1e-10 * np.max(np.abs(want))
