"""The water/soil viscosity laws as scalar functions, against hand-computed values:
Smagorinsky (seed eq. 9), Mohr-Coulomb (eq. 14, NOTES.md item 7), Chezy (eq. 15) and the
suspension blend (eq. 16 with the third branch over 1 - upper, NOTES.md item 5)."""
import math

import numpy as np
import pytest
from numba import njit

from sph_core.physics.soil.mohr_coulomb import mohr_coulomb_for, soil_viscosity, yield_viscosity
from sph_core.physics.suspension.chezy import (SOIL, SUSPENSION, WATER, blend, chezy_for,
                                               chezy_viscosity, phase_labels)
from sph_core.physics.turbulence.smagorinsky import (eddy_viscosity, smagorinsky_for,
                                                     strain_magnitude, turbulent_viscosity)
from sph_core.scene import Material


def test_strain_magnitude_counts_off_diagonals_twice():
    # 1 + 4 + 9 + 2 (16 + 25 + 36) = 168
    assert strain_magnitude(1.0, 2.0, 3.0, 4.0, 5.0, 6.0) == pytest.approx(math.sqrt(168.0), rel=1e-14)
    # simple shear u = g y: eps_xy = eps_yx = g, so S* = sqrt(2) g
    assert strain_magnitude(0.0, 0.0, 0.0, 3.0, 0.0, 0.0) == pytest.approx(3.0 * math.sqrt(2.0))


def test_smagorinsky_eddy_viscosity():
    # rho (C_S h)^2 S* = 1000 (0.1 * 0.024)^2 * 10 = 0.0576 Pa s
    law = smagorinsky_for(0.1, 0.024)
    assert law.l2 == pytest.approx(5.76e-6, rel=1e-12)
    assert turbulent_viscosity(law, 1000.0, 10.0) == pytest.approx(0.0576, rel=1e-12)
    assert eddy_viscosity(law.l2, 1000.0, 0.0) == 0.0


def test_mohr_coulomb_yield_viscosity():
    c, sin30, cap = 100.0, 0.5, 5000.0
    # (C + p sin Phi) / S* = (100 + 2000 * 0.5) / 4 = 275 Pa s
    assert yield_viscosity(c, sin30, cap, 2000.0, 4.0) == pytest.approx(275.0, rel=1e-14)
    # p < 0 is clamped: only the cohesion yields, 100 / 4 = 25 Pa s (not (100 - 1000)/4 < 0)
    assert yield_viscosity(c, sin30, cap, -2000.0, 4.0) == pytest.approx(25.0, rel=1e-14)
    assert yield_viscosity(0.0, sin30, cap, -2000.0, 4.0) == 0.0
    # S* = 0: the cap, without a division by zero (also for zero yield stress)
    assert yield_viscosity(c, sin30, cap, 2000.0, 0.0) == cap
    assert yield_viscosity(0.0, sin30, cap, -5.0, 0.0) == cap
    # a slow strain rate reaches the cap: 1100 / 1e-3 = 1.1e6 > 5000
    assert yield_viscosity(c, sin30, cap, 2000.0, 1e-3) == cap


@njit
def law_viscosity(law, mat, p, s_star):
    """The soil law's term (a numba overload: called from compiled code)."""
    return soil_viscosity(law, mat, p, s_star)


def test_mohr_coulomb_record_from_materials():
    mats = [Material("water", 1000.0, 1e-3),
            Material("sand", 1600.0, 0.0, friction_angle=30.0, cohesion=100.0, max_viscosity=5000.0)]
    law = mohr_coulomb_for(mats)
    assert list(law.is_soil) == [False, True]
    assert law.sin_phi[1] == pytest.approx(0.5, rel=1e-14)
    assert law_viscosity(law, 1, 2000.0, 4.0) == pytest.approx(275.0, rel=1e-14)


def test_chezy_viscosity():
    # rho_s C_f |v|^2 / S* + mu_t = 1540 * 0.01 * 0.25 / 5 + 0.01 = 0.78 Pa s
    assert chezy_viscosity(1540.0, 0.01, 0.25, 5.0, 0.01, 5000.0) == pytest.approx(0.78, rel=1e-14)
    # S* -> 0 is guarded by the soil's cap
    assert chezy_viscosity(1540.0, 0.01, 0.25, 0.0, 0.01, 5000.0) == pytest.approx(5000.01)
    assert chezy_viscosity(1540.0, 0.01, 0.0, 0.0, 0.0, 5000.0) == 5000.0


@pytest.mark.parametrize("lower, upper", [(0.3, 0.6), (0.2, 0.5)])
def test_suspension_blend_is_continuous_and_ends_at_the_soil_viscosity(lower, upper):
    mu_l, mu_c, mu_s = 1e-3, 2.0, 5000.0
    f = lambda c: blend(c, lower, upper, mu_l, mu_c, mu_s)
    assert f(0.0) == mu_l
    assert f(0.5 * lower) == pytest.approx(0.5 * (mu_l + mu_c), rel=1e-14)
    assert f(0.5 * (lower + upper)) == mu_c
    assert f(1.0) == pytest.approx(mu_s, rel=1e-14)  # the printed (1 - 0.3) would give less
    c = upper + 0.5 * (1.0 - upper)
    assert f(c) == pytest.approx(0.5 * (mu_c + mu_s), rel=1e-14)
    d = 1e-9
    for t in (lower, upper):
        assert abs(f(t + d) - f(t - d)) <= 4.0 * mu_s * d / (1.0 - upper)
        assert f(t) == pytest.approx(mu_c, rel=1e-12)


def test_blend_hand_values_at_the_seed_thresholds():
    # c = 0.8: 2 + (5000 - 2) (0.8 - 0.6) / 0.4 = 2501 Pa s
    assert blend(0.8, 0.3, 0.6, 1e-3, 2.0, 5000.0) == pytest.approx(2501.0, rel=1e-14)
    # c = 0.15: 1e-3 + (2 - 1e-3) 0.15 / 0.3 = 1.0005 Pa s
    assert blend(0.15, 0.3, 0.6, 1e-3, 2.0, 5000.0) == pytest.approx(1.0005, rel=1e-14)


def test_phase_labels_follow_the_blend_regimes():
    c = np.array([0.0, 0.3, 0.30001, 0.59, 0.6, 1.0])
    assert list(phase_labels(c, 0.3, 0.6)) == [WATER, WATER, SUSPENSION, SUSPENSION, SOIL, SOIL]


def test_chezy_record_needs_one_soil_and_a_liquid():
    water = Material("water", 1000.0, 1e-3)
    sand = Material("sand", 1540.0, 0.0, friction_angle=30.0, max_viscosity=5000.0)
    r = chezy_for([water, sand])
    assert (r.rho_s, r.cap, r.liquid, r.soil) == (1540.0, 5000.0, 0, 1)
    with pytest.raises(ValueError):
        chezy_for([sand])


def test_mu_i_viscosity_against_hand_values_and_its_limits():
    from sph_core.physics.soil.mu_i import mu_i_viscosity

    mu_s, dmu, i0, d, rho_s = 0.6, 0.28, 0.4, 1e-3, 2500.0
    c, cap, p = 50.0, 1e7, 1000.0
    s_star = 4.0 * math.sqrt(2.0)  # |gamma| = S* / sqrt(2) = 4 1/s
    inertial = d * 4.0 / math.sqrt(p / rho_s)  # 0.2
    mu = mu_s + dmu / (i0 / inertial + 1.0)  # 0.6 + 0.28 / 3
    k = d * math.sqrt(rho_s)
    eta = mu_i_viscosity(c, mu_s, cap, dmu, i0, k, p, s_star)
    assert eta == pytest.approx((c + mu * p) / 4.0, rel=1e-14)
    # |tau| = sqrt(tau:tau / 2) = eta |gamma| = C + mu(I) p: the yield surface of Jop et al.
    assert eta * s_star / math.sqrt(2.0) == pytest.approx(c + mu * p, rel=1e-14)
    # slow shear: mu -> mu_s; fast: mu -> mu_s + delta_mu
    slow = mu_i_viscosity(0.0, mu_s, 1e15, dmu, i0, k, p, 1e-6) * 1e-6 / math.sqrt(2.0) / p
    fast = mu_i_viscosity(0.0, mu_s, 1e15, dmu, i0, k, p, 1e6) * 1e6 / math.sqrt(2.0) / p
    assert slow == pytest.approx(mu_s, rel=1e-5) and fast == pytest.approx(mu_s + dmu, rel=1e-3)
    # at rest and in tension: the cap, and only the cohesion yields
    assert mu_i_viscosity(c, mu_s, 5000.0, dmu, i0, k, p, 0.0) == 5000.0
    assert mu_i_viscosity(c, mu_s, cap, dmu, i0, k, -p, s_star) == pytest.approx(c / 4.0, rel=1e-14)


def test_mu_i_record_from_materials():
    from sph_core.physics.soil.mu_i import mu_i_for

    mats = [Material("water", 1000.0, 1e-3),
            Material("sand", 1600.0, 0.0, friction_angle=45.0, cohesion=0.0, max_viscosity=1e7)]
    law = mu_i_for(mats, {"delta_mu": 0.28, "i0": 0.4, "grain_diameter": 1e-3, "grain_density": 2500.0})
    assert list(law.is_soil) == [False, True] and law.mu_s[1] == pytest.approx(1.0, rel=1e-14)
    # p = 1000 Pa, |gamma| = 4 1/s: I = 1e-3 * 4 / sqrt(1000 / 2500) = 0.00632..., eta = mu(I) p / 4
    inertial = 4e-3 / math.sqrt(0.4)
    expected = (1.0 + 0.28 / (0.4 / inertial + 1.0)) * 1000.0 / 4.0
    assert law_viscosity(law, 1, 1000.0, 4.0 * math.sqrt(2.0)) == pytest.approx(expected, rel=1e-14)


def test_mu_i_is_refused_keys_of_another_model():
    from sph_core.scene import scene_from_dict
    from sph_core.schema import SceneError
    from coupling.validation import granular_collapse

    d = granular_collapse.scene_dict(0.01)
    d["effects"]["soil"] = {"delta_mu": 0.3}
    with pytest.raises(SceneError, match=r"effects.soil.delta_mu.*0.3.*mu-i"):
        scene_from_dict(d, "collapse.toml")


def test_richardson_recovers_the_limit_and_order_of_a_power_law_and_refuses_oscillation():
    from coupling.validation.soil_convergence import richardson

    for p, dxs in ((1.0, (0.005, 1 / 300, 0.0025)), (2.0, (0.004, 0.00283, 0.002)), (0.5, (0.8, 0.4, 0.2))):
        f0, order = richardson(dxs, [0.049 + 5.9 * h ** p for h in dxs])
        assert f0 == pytest.approx(0.049, rel=1e-9) and order == pytest.approx(p, rel=1e-9)
    assert all(math.isnan(x) for x in richardson((0.004, 0.00283, 0.002), (0.142, 0.146, 0.1455)))


def test_diagnosis_candidates_combine_with_plus():
    from coupling.validation.soil_convergence import candidate, known

    both = candidate("mu_max_3000+extrapolated_wall_stress", 0.0075, "sand-column")
    assert both["materials"][0]["max_viscosity"] == 3000.0
    assert both["boundary"] == {"wall_stress": "extrapolated"}
    assert candidate("seed", 0.0075, "sand-column")["materials"][0]["max_viscosity"] != 3000.0
    assert known("mu_max_3000+mach_0.035") and not known("mu_max_3000+mach_0.04")
    with pytest.raises(ValueError, match="no candidate 'mach_0.04'"):
        candidate("mu_max_3000+mach_0.04", 0.0075, "sand-column")


def test_the_deposits_extent_and_edge_ignore_a_straggler_and_do_not_scale_with_dx():
    """A cone of sand, radius 0.06 m, sampled on cubic lattices of three spacings (their stairs off the cone by up to a spacing), plus one
    parcel left 2 cm ahead: the farthest particle moves with it, the 99 % extent and the edge
    stay within 1.5 spacings of the cone's, and the 99 % extent is the cone's 0.94 R (volume share
    3 x^2 - 2 x^3 = 0.99)."""
    from coupling.validation.deposit import distances, edge, volume_extent

    R, H = 0.06, 0.02
    for dx in (0.005, 1 / 300, 0.0025):
        g = np.arange(-R, R + dx, dx) + dx / 2
        x, y, z = (a.ravel() for a in np.meshgrid(g, g, np.arange(0, H, dx) + dx / 2, indexing="ij"))
        r = np.hypot(x, y)
        keep = z < H * (1 - r / R)
        pos = np.c_[x[keep], y[keep], z[keep]]
        pos = np.vstack([pos, [[R + 0.02, 0.0, dx / 2]]])
        dist = distances(pos, 3)
        assert dist.max() == pytest.approx(R + 0.02, abs=1e-12)
        assert volume_extent(dist, 0.99) == pytest.approx(0.94 * R, abs=1.5 * dx)
        assert volume_extent(dist, 0.99) == pytest.approx(volume_extent(dist[:-1], 0.99), abs=0.1 * dx)
        # the cone is EDGE_THICKNESS x 0.1 m = 1 mm thick at 0.95 R
        assert edge(dist, dx, 3, 0.1, 0.005) == pytest.approx(0.95 * R, abs=1.5 * dx)


def test_a_kept_collapse_reads_back_with_the_measures_it_reported(tmp_path):
    """one(keep=...) saves the deposit; read back, it gives the same extents and edge as the run
    reported, and the thickness-profile figure draws it."""
    from coupling.validation.soil_convergence import deposit_measures, kept_run, one, profile_figure

    r = one("seed", 0.012, "granular", keep=tmp_path)
    (path,) = tmp_path.glob("*.npz")
    case, name, dx, pos = kept_run(path)
    assert (case, name, dx) == ("granular", "seed", 0.012) and np.all(pos[:, 2] == 0.0)
    m = deposit_measures(case, dx, pos)
    assert m["farthest_m"] == pytest.approx(r["runout_m"], abs=1e-12)
    assert all(m[k] == r[k] for k in ("extent_95_m", "extent_99_m", "edge_m"))
    assert r["extent_95_m"] < r["extent_99_m"] <= r["runout_m"]
    assert profile_figure([path], tmp_path / "profiles.png").stat().st_size > 10_000
