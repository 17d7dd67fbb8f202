"""Density diffusion (delta-SPH with the hydrostatic correction of Fourtakas et al. 2019)."""
import numpy as np
import pytest

from sph_core import Solver, scene_from_dict
from sph_core.physics.density_diffusion.fourtakas import density_diffusion_for

from tests.test_sph_solver import tank


def diffusion_rate(solver, record):
    """The diffusive part of drho/dt at the solver's state with `record` (None: without)."""
    keep = solver.fx
    solver.fx = keep._replace(density_diffusion=None)
    solver._rates()
    plain = solver.fields.drho.copy()
    solver.fx = keep._replace(density_diffusion=record)
    solver._rates()
    with_it = solver.fields.drho.copy()
    solver.fx = keep
    return with_it - plain


@pytest.fixture(scope="module")
def still():
    effects = {"gravity": {}, "viscosity": {}, "density_diffusion": {}}
    return Solver(scene_from_dict(tank(effects=effects), "t"))


def test_hydrostatic_densities_do_not_diffuse(still):
    s = still
    p = s.particles
    z = p.pos[:, 1]
    interior = (p.group < 0) & (z > 0.1) & (z < 0.3) & (p.pos[:, 0] > 0.1) & (p.pos[:, 0] < 0.9)
    corrected = diffusion_rate(s, s.fx.density_diffusion)
    uncorrected = diffusion_rate(s, density_diffusion_for(0.1, s.h, s.eos, None))
    # without the correction the hydrostatic gradient itself diffuses at the kernel's edges;
    # inside the fluid the Laplacian of a linear profile vanishes either way, so compare at the
    # top and bottom layers, where the support is truncated
    edge = (p.group < 0) & ((z < 0.05) | (z > 0.35))
    assert np.abs(uncorrected[edge]).max() > 1.0  # [kg/m^3/s]: a real spurious flux
    # what remains is the Tait curvature: the correction is linear in the pressure difference
    # about rho0, the start densities follow eq. 10 exactly (1 % compressed at the bottom)
    assert np.abs(corrected[edge]).max() < 0.04 * np.abs(uncorrected[edge]).max()
    assert np.abs(corrected[interior]).max() < 0.04 * np.abs(uncorrected[edge]).max()


def test_diffusion_conserves_volume_weighted_density_and_smooths_a_bump(still):
    s = still
    p = s.particles
    saved = p.rho.copy()
    rng = np.random.default_rng(3)
    fluid = p.group < 0
    p.rho[fluid] *= 1.0 + 1e-3 * rng.standard_normal(fluid.sum())
    bump = np.flatnonzero(fluid)[len(np.flatnonzero(fluid)) // 2]
    p.rho[bump] *= 1.01
    d = diffusion_rate(s, s.fx.density_diffusion)
    v = p.mass / p.rho
    # antisymmetric pair terms: sum_i V_i D_i vanishes to round-off
    assert abs(np.sum(v * d)) < 1e-10 * np.sum(v * np.abs(d))
    assert d[bump] < 0.0 and d[bump] == d[fluid].min()
    assert np.all(d[~fluid] == 0.0)  # walls take no part
    p.rho[:] = saved
