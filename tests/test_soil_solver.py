"""The water/soil effects inside the solver: scene tables, the effective viscosity mu* of
each particle (eqs. 8-9, 14-16) as stress_pass computes it, the soil concentration of
eq. 16, the eq. 17 viscous limit, layered hydrostatic start, and that an effect that is
off allocates nothing."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sph_core.kernel import w_array
from sph_core.scene import scene_from_dict
from sph_core.schema import SceneError
from sph_core.solver import Solver

DX = 0.01
RHO_W, RHO_S = 1000.0, 1600.0


def two_layer(effects=("viscosity", "turbulence", "soil", "suspension"), n=12, **extra):
    """Water (n x n/2) over sand (n x n/2), no walls, no gravity, v_max = 1."""
    a = n * DX
    d = {
        "scene": {"name": "layers", "dim": 2, "dx": DX, "end_time": 0.1},
        "domain": {"min": [-0.2 * a] * 2, "max": [1.2 * a] * 2},
        "sound": {"v_max": 1.0},
        "materials": [{"name": "water", "rho0": RHO_W, "viscosity": 1e-3},
                      {"name": "sand", "rho0": RHO_S, "friction_angle": 30.0, "cohesion": 50.0,
                       "max_viscosity": 2000.0}],
        "blocks": [{"kind": "box", "material": "sand", "min": [0, 0], "max": [a, a / 2]},
                   {"kind": "box", "material": "water", "min": [0, a / 2], "max": [a, a]}],
        "effects": {name: {} for name in effects},
    }
    d.update(extra)
    return d


def evaluate(s):
    s._rates()
    s._acceleration()


def stirred(effects, seed=0, mix=False):
    """Random velocities and densities; with mix, the two rows either side of the
    interface get random materials (a suspension band)."""
    s = Solver(scene_from_dict(two_layer(effects), "layers"))
    rng = np.random.default_rng(seed)
    p = s.particles
    if mix:
        band = np.abs(p.pos[:, 1] - 6 * DX) < DX
        p.mat[band] = rng.integers(0, 2, band.sum())
        p.rho[:] = s.eos.rho0[p.mat]
        p.mass[:] = p.rho * DX ** 2
    p.vel[:, :2] = rng.normal(0.0, 0.3, (p.n, 2))
    p.rho[:] *= 1.0 + rng.uniform(-0.01, 0.01, p.n)  # pressures of both signs
    evaluate(s)
    return s


def s_star(strain):
    return np.sqrt((strain[:, :3] ** 2).sum(1) + 2.0 * (strain[:, 3:] ** 2).sum(1))


# --- scene tables ------------------------------------------------------------------------

def test_effect_defaults_and_soil_material():
    s = scene_from_dict(two_layer(), "layers")
    assert s.effects["turbulence"] == {"model": "smagorinsky", "cs": 0.1}
    assert s.effects["soil"] == {"model": "mohr-coulomb"}
    assert s.effects["suspension"] == {"model": "chezy", "cf": 0.01, "lower": 0.3, "upper": 0.6}
    water, sand = s.materials
    assert not water.is_soil and sand.is_soil and sand.cohesion == 50.0


@pytest.mark.parametrize("effects, why", [
    (("turbulence",), "needs [effects.viscosity]"),
    (("viscosity", "suspension"), "needs [effects.soil]"),
])
def test_effects_that_need_others(effects, why):
    with pytest.raises(SceneError, match=why.replace("[", r"\[").replace("]", r"\]")):
        scene_from_dict(two_layer(effects), "layers")


def test_soil_effect_needs_a_soil_material():
    d = two_layer(("viscosity", "soil"))
    for k in ("friction_angle", "cohesion", "max_viscosity"):
        d["materials"][1].pop(k)
    with pytest.raises(SceneError, match="no soil material"):
        scene_from_dict(d, "layers")


def test_cohesion_without_friction_angle_is_rejected():
    d = two_layer(("viscosity",))
    d["materials"][0]["cohesion"] = 10.0
    with pytest.raises(SceneError, match=r"materials\[0\].cohesion"):
        scene_from_dict(d, "layers")


@pytest.mark.parametrize("params", [{"lower": 0.6, "upper": 0.3}, {"upper": 1.0}, {"cs": 0.1}])
def test_bad_suspension_parameters(params):
    d = two_layer()
    d["effects"]["suspension"] = params
    with pytest.raises(SceneError, match="effects.suspension"):
        scene_from_dict(d, "layers")


# --- off costs nothing -------------------------------------------------------------------

def test_disabled_soil_effects_allocate_nothing_and_leave_mu_newtonian():
    s = stirred(("viscosity",))
    assert s.fx.turbulence is None and s.fx.soil is None and s.fx.suspension is None
    assert s.fields.conc.size == 0
    mu = np.array([1e-3, 0.0])[s.particles.mat]  # the materials' own mu
    assert np.array_equal(s.fields.mu_eff, mu)
    # phases then come from the material
    assert np.array_equal(s.phase(), np.where(s.particles.mat == 1, 2, 0))


# --- mu* per particle ---------------------------------------------------------------------

def test_smagorinsky_adds_rho_cs2h2_sstar_to_mu():
    s = stirred(("viscosity", "turbulence"))
    p = s.particles
    mu_t = p.rho * (0.1 * s.h) ** 2 * s_star(s.fields.strain)
    mu = np.array([1e-3, 0.0])[p.mat]
    assert np.max(mu_t) > 10 * 1e-3  # turbulence matters here
    np.testing.assert_allclose(s.fields.mu_eff, mu + mu_t, rtol=1e-12)


def test_soil_particles_follow_mohr_coulomb_water_stays_newtonian():
    s = stirred(("viscosity", "soil"))
    p = s.particles
    sand = p.mat == 1
    assert (s.fields.p[sand] < 0).any() and (s.fields.p[sand] > 0).any()
    ss = s_star(s.fields.strain)
    tau_y = 50.0 + np.maximum(s.fields.p, 0.0) * 0.5
    expect = np.where(sand, np.minimum(tau_y / ss, 2000.0), 1e-3)
    np.testing.assert_allclose(s.fields.mu_eff, expect, rtol=1e-12)
    assert np.all(s.fields.mu_eff[sand] < 2000.0)  # stirred: well below the cap
    # at rest (S* = 0) the soil takes the cap and the viscous limit of eq. 17 sees it
    p.vel[:] = 0.0
    p.rho[:] = s.eos.rho0[p.mat]
    evaluate(s)
    assert np.all(s.fields.mu_eff[sand] == 2000.0)
    dt_visc = 0.2 * RHO_S * s.h ** 2 / 2000.0
    assert s.stable_dt() == pytest.approx(min(dt_visc, 0.2 * s.h / s.eos.c), rel=1e-12)
    assert dt_visc < 0.2 * s.h / s.eos.c


def test_concentration_is_the_shepard_soil_fraction():
    s = stirred(("viscosity", "soil", "suspension"), mix=True)
    p = s.particles
    x = p.pos[:, :2]
    tree = cKDTree(x)
    vol = p.mass / p.rho
    soil = (p.mat == 1).astype(float)
    expect = np.empty(p.n)
    for i in range(p.n):
        j = np.array(tree.query_ball_point(x[i], s.h * (1 - 1e-12)))
        wv = vol[j] * w_array(np.linalg.norm(x[j] - x[i], axis=1), s.h, 2)
        expect[i] = (wv * soil[j]).sum() / wv.sum()
    np.testing.assert_allclose(s.fields.conc, expect, rtol=1e-12, atol=1e-14)
    z = x[:, 1]
    a2 = 6 * DX
    assert np.all(s.fields.conc[z < a2 - DX - s.h] == 1.0) and np.all(s.fields.conc[z > a2 + DX + s.h] == 0.0)
    assert set(np.unique(s.phase())) == {0, 1, 2}


def test_suspension_blends_water_chezy_and_soil():
    s = stirred(("viscosity", "turbulence", "soil", "suspension"), mix=True)
    p = s.particles
    ss = s_star(s.fields.strain)
    mu_t = p.rho * (0.1 * s.h) ** 2 * ss
    mu_l = 1e-3 + mu_t
    mu_s = np.minimum((50.0 + np.maximum(s.fields.p, 0.0) * 0.5) / ss, 2000.0) + mu_t
    v2 = (p.vel ** 2).sum(1)
    mu_c = np.minimum(RHO_S * 0.01 * v2 / ss, 2000.0) + mu_t
    c = s.fields.conc
    expect = np.where(c <= 0.3, mu_l + (mu_c - mu_l) * c / 0.3,
                      np.where(c < 0.6, mu_c, mu_c + (mu_s - mu_c) * (c - 0.6) / 0.4))
    np.testing.assert_allclose(s.fields.mu_eff, expect, rtol=1e-11)
    assert ((c > 0.3) & (c < 0.6)).any()


# --- two phases ---------------------------------------------------------------------------

def test_layered_hydrostatic_start_carries_the_water_weight_into_the_soil():
    d = two_layer(("gravity", "viscosity", "soil"), n=20)
    d.pop("sound")
    d["initial"] = {"hydrostatic_level": 20 * DX}
    s = Solver(scene_from_dict(d, "layers"))
    p = s.particles
    z = p.pos[:, 1]
    g = 9.81
    expect = np.where(p.mat == 0, RHO_W * g * (0.2 - z), RHO_W * g * 0.1 + RHO_S * g * (0.1 - z))
    np.testing.assert_allclose(s.pressure(), expect, rtol=1e-9, atol=1e-6)
