"""Soil and two-phase runs, small and fast: a 2D granular column collapse with the
Mohr-Coulomb viscosity (eq. 14) comes to rest, stable, with a runout well short of a
Newtonian fluid of the same density; water resting on a soil bed (rho_s / rho_w = 1.6)
keeps its interface."""
import math

import numpy as np
import pytest

from coupling.validation import granular_collapse
from sph_core.scene import scene_from_dict
from sph_core.solver import Solver


def test_granular_column_comes_to_rest_short_of_a_newtonian_fluid(tmp_path):
    r = granular_collapse.run(out=tmp_path, progress=False)
    assert r["stable"] and r["at_rest"]
    assert r["density_deviation_max"] < 0.03
    assert r["min_z_m"] > 0.0  # no particle through the floor
    L0 = granular_collapse.L0
    # the column spreads but stops: a wrong yield law (no friction, p not clamped,
    # degrees taken as radians) runs out like the fluid, which reaches the far wall
    assert 1.5 * L0 < r["runout_m"] < 0.6 * r["runout_newtonian_m"]
    assert r["runout_newtonian_m"] > 0.85 * granular_collapse.FLOOR
    assert r["t_newtonian_s"] < r["t_rest_s"]  # and gets there while the sand has stopped
    assert (tmp_path / "granular_collapse.png").stat().st_size > 10_000
    assert (tmp_path / "snapshots" / "snap_00000.h5").is_file()


DX = 0.01
H_S, H_W, WIDTH = 0.1, 0.1, 0.2  # soil bed, water above, tank width [m]


def bed_scene(extra_effects=()):
    effects = {"gravity": {}, "viscosity": {}, "xsph": {}, "soil": {}}
    effects.update({k: {} for k in extra_effects})
    return scene_from_dict({
        "scene": {"name": "bed", "dim": 2, "dx": DX, "end_time": 0.3},
        "domain": {"min": [-4 * DX, -4 * DX], "max": [WIDTH + 4 * DX, 1.5 * (H_S + H_W)]},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3},
                      {"name": "sand", "rho0": 1600.0, "friction_angle": 30.0,
                       "max_viscosity": 1000.0}],
        "blocks": [
            {"kind": "box", "material": "sand", "min": [0, 0], "max": [WIDTH, H_S]},
            {"kind": "box", "material": "water", "min": [0, H_S], "max": [WIDTH, H_S + H_W]},
            {"kind": "tank", "material": "sand", "wall": "tank", "min": [0, 0],
             "max": [WIDTH, 1.2 * (H_S + H_W)]},
        ],
        "initial": {"hydrostatic_level": H_S + H_W},
        "effects": effects,
    }, "bed")


@pytest.mark.parametrize("extra", [(), ("turbulence", "suspension")], ids=["soil", "suspension"])
def test_water_resting_on_a_soil_bed_keeps_its_interface(extra):
    s = Solver(bed_scene(extra))
    s.advance_to(0.3)
    p = s.particles
    fl = p.group < 0
    assert np.all(np.isfinite(p.pos)) and np.all(np.isfinite(p.vel))
    dev = np.abs(p.rho[fl] / s.eos.rho0[p.mat[fl]] - 1.0)
    assert dev.max() < 0.03
    z = p.pos[:, 1]
    sand, water = fl & (p.mat == 1), fl & (p.mat == 0)
    # no particle crosses the interface z = H_S by more than one spacing
    assert z[sand].max() < H_S + DX and z[water].min() > H_S - DX
    assert z[fl].min() > 0.0
    # and the bed is at rest: spurious speeds far below sqrt(g H)
    assert np.sqrt((p.vel[fl] ** 2).sum(1)).max() < 0.05 * math.sqrt(9.81 * (H_S + H_W))
    if extra:
        assert set(np.unique(s.phase()[fl])) <= {0, 1, 2}


def collapse_runout(soil: dict, phi: float, dx: float = 0.008) -> float:
    d = granular_collapse.scene_dict(dx, end_time=0.25, phi=phi)
    d["effects"]["soil"] = soil
    r = granular_collapse.collapse(scene_from_dict(d, "collapse"), 0.25, False, False)
    assert r["stable"]
    return float(r["front"][-1])


def test_mu_i_with_no_rate_gain_is_the_seed_law_at_its_equivalent_angle_and_the_gain_shortens_the_runout():
    """mu(I) with delta_mu = 0 is eq. 14 with sin(Phi') = sqrt(2) tan(Phi) (the two laws' stress
    norms differ by sqrt(2)): the same run to round-off. The rate gain adds friction where the
    grains shear fast: the column runs out shorter."""
    phi = 20.0
    phi_seed = math.degrees(math.asin(math.sqrt(2.0) * math.tan(math.radians(phi))))
    plain = collapse_runout({"model": "mu-i", "delta_mu": 0.0}, phi)
    seed = collapse_runout({}, phi_seed)
    assert plain == pytest.approx(seed, abs=1e-9)
    assert plain > 1.5 * granular_collapse.L0  # it did collapse
    gained = collapse_runout({"model": "mu-i", "delta_mu": 0.5, "grain_diameter": 2e-3}, phi)
    assert gained < plain - 0.5 * 0.008
