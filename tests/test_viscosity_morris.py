"""The Morris laminar viscosity variant ([effects.viscosity] law = "morris")."""
import numpy as np
import pytest

from sph_core.schema import SceneError
from sph_core.solver import Solver

from tests.test_sph_pairs import DX, RHO0, fluid_scene, interior

MU = 1.0e-3  # [Pa s]


def sheared(dim, profile, law="morris", n_side=20):
    """A fluid box at rest density (p = 0) with v_x = profile(y) [m/s]."""
    s = Solver(fluid_scene(dim, n_side, MU, {"viscosity": {"law": law}}))
    p = s.particles
    p.vel[:, 0] = profile(p.pos[:, 1])
    p.rho[:] = RHO0
    s._rates()
    s._acceleration()
    return s


@pytest.mark.parametrize("dim", [2, 3])
def test_a_parabolic_shear_gets_the_laplacian_of_its_velocity(dim):
    # v_x = U y^2 / L: d2v/dy2 = 2 U / L, so a_x = nu 2 U / L everywhere inside
    u, length = 0.5, 20 * DX
    s = sheared(dim, lambda y: u * y * y / length, n_side=20 if dim == 2 else 12)
    inner = interior(s, 20 if dim == 2 else 12, 1.1 * s.h)
    want = MU / RHO0 * 2.0 * u / length
    ax = s.fields.acc[inner, 0]
    assert np.abs(ax / want - 1.0).max() < 0.03
    assert np.abs(s.fields.acc[inner, 1:]).max() < 1e-6 * want


def test_a_linear_shear_feels_no_viscous_force_inside():
    s = sheared(2, lambda y: 0.5 * y / (20 * DX))
    inner = interior(s, 20, 1.1 * s.h)
    assert np.abs(s.fields.acc[inner]).max() < 1e-9 * MU / RHO0 * 0.5 / (20 * DX) ** 2
    assert not s.fields.strain.any()  # eq. 7 is not computed for this law


def test_morris_viscosity_conserves_momentum_and_agrees_with_newtonian():
    rng = np.random.default_rng(4)
    field = rng.normal(0.0, 1.0, 3)
    profile = lambda y: field[0] * np.sin(7.0 * y) + field[1] * y  # noqa: E731
    m, n = sheared(2, profile), sheared(2, profile, law="newtonian")
    p = m.particles
    ma = p.mass[:, None] * m.fields.acc
    assert np.abs(ma.sum(axis=0)).max() < 1e-12 * np.abs(ma).sum()
    inner = interior(m, 20, 1.1 * m.h)
    # the two discretisations of the same viscous term agree inside the fluid
    np.testing.assert_allclose(m.fields.acc[inner, 0], n.fields.acc[inner, 0], rtol=0.05,
                               atol=0.02 * np.abs(n.fields.acc[inner, 0]).max())


def test_morris_refuses_the_laws_that_need_the_strain_rate():
    with pytest.raises(SceneError, match=r"effects\.viscosity\.law = 'morris': cannot run with \[effects\.turbulence\]"):
        fluid_scene(2, 4, MU, {"viscosity": {"law": "morris"}, "turbulence": {}})
