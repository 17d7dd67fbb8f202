"""Kernel gradient correction (sph_core/physics/gradient_correction/bonet_lok.py).

Facts checked:
- with L_i, sum_j V_j (f_j - f_i) L_i grad_i W_ij is the exact gradient of a linear f at every
  particle of a disordered box, its faces and corners included (no fading); the plain sum is not;
- the corrected pressure force conserves total momentum to round-off;
- a standing wave (linear theory, first sloshing mode) keeps its height: with the correction
  it loses under 2.5 % a period at a coarse dx, without it over 6 %.
"""
import math

import numpy as np
import pytest

from sph_core.kernel import dw_dr_array
from sph_core.levels import level_points
from sph_core.physics.body_force.gravity import G
from sph_core.scene import scene_from_dict
from sph_core.schema import SceneError
from sph_core.solver import Solver
from waves.reflection import harmonic_amplitude
from tests.test_sph_pairs import DX, RHO0, fluid_scene


def perturbed_box(dim, n_side, effects, seed=0):
    s = Solver(fluid_scene(dim, n_side, effects=effects))
    rng = np.random.default_rng(seed)
    p = s.particles
    p.pos[:, :dim] += rng.uniform(-0.25 * DX, 0.25 * DX, (p.n, dim))
    s.sort()
    p = s.particles
    p.vel[:, :dim] = rng.normal(0.0, 1.0, (p.n, dim))
    p.rho[:] = RHO0 * (1.0 + rng.uniform(-0.01, 0.01, p.n))
    s._rates()
    s._acceleration()
    return s


def gradients(s, f, corrected):
    """sum_j V_j (f_j - f_i) [L_i] grad_i W_ij at every particle, from the solver's pair lists."""
    p, dim = s.particles, s.dim
    start, count, pairs, _ = s.pair_lists()
    out = np.zeros((p.n, dim))
    for i in range(p.n):
        j = pairs[start[i]: start[i] + count[i]]
        r = p.pos[i, :dim] - p.pos[j, :dim]
        d = np.sqrt((r ** 2).sum(axis=1))
        dw = (dw_dr_array(d, s.h, dim) / d)[:, None] * r
        g = ((p.mass[j] / p.rho[j] * (f[j] - f[i]))[:, None] * dw).sum(axis=0)
        if corrected:
            c = s.fields.corr[i]
            L = np.array([[c[0], c[3], c[4]], [c[3], c[1], c[5]], [c[4], c[5], c[2]]])[:dim, :dim]
            g = L @ g
        out[i] = g
    return out


@pytest.mark.parametrize("dim, n_side", [(2, 14), (3, 7)])
def test_corrected_gradient_is_exact_for_a_linear_field(dim, n_side):
    s = perturbed_box(dim, n_side, {"gradient_correction": {"fade": 0.0, "full": 0.1}})
    slope = np.array([0.7, -1.3, 2.1])[:dim]
    f = s.particles.pos[:, :dim] @ slope + 5.0
    exact = np.abs(gradients(s, f, True) - slope).max()
    plain = np.abs(gradients(s, f, False) - slope).max()
    assert exact < 1e-10 * np.abs(slope).max()
    assert plain > 0.1 * np.abs(slope).max()  # the faces: half a kernel


@pytest.mark.parametrize("dim, n_side", [(2, 20), (3, 9)])
def test_corrected_pressure_force_conserves_momentum(dim, n_side):
    s = perturbed_box(dim, n_side, {"viscosity": {}, "gradient_correction": {}})
    p = s.particles
    assert np.abs(s.fields.corr - [1, 1, 1, 0, 0, 0]).max() > 0.05  # the correction acts
    ma = p.mass[:, None] * s.fields.acc
    assert np.max(np.abs(ma.sum(axis=0))) < 1e-12 * np.abs(ma).sum()


def standing_wave(correction, dx=0.2, length=4.8, depth=3.0, amplitude=0.15, periods=4):
    """First sloshing mode of a closed tank started from still level with the velocity of
    linear theory (phi = A cosh(k z) cos(k x) cos(w t)); returns the mode's amplitude over
    each period (a least-squares fit at theory's frequency, waves.reflection)."""
    k = math.pi / length
    omega = math.sqrt(G * k * math.tanh(k * depth))
    t = 3 * dx
    effects = {"gravity": {}, "viscosity": {}, "xsph": {}, "density_diffusion": {}}
    if correction:
        effects["gradient_correction"] = {}
    s = Solver(scene_from_dict({
        "scene": {"name": "standing_wave", "dim": 2, "dx": dx, "end_time": 100.0},
        "domain": {"min": [-t - dx, -t - dx], "max": [length + t + dx, depth + 2.0]},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3}],
        "blocks": [{"name": "water", "kind": "box", "material": "water", "min": [0.0, 0.0],
                    "max": [length, depth]},
                   {"name": "tank", "kind": "tank", "material": "water", "wall": "tank",
                    "min": [0.0, 0.0], "max": [length, depth + 1.0]}],
        "sound": {"v_max": 5.5},
        "initial": {"hydrostatic_level": depth},
        "effects": effects}, "standing_wave"))
    p = s.particles
    fl = p.group < 0
    a = amplitude * omega / (k * math.sinh(k * depth))
    x, z = p.pos[fl, 0], p.pos[fl, 1]
    p.vel[fl, 0] = -a * k * np.cosh(k * z) * np.sin(k * x)
    p.vel[fl, 1] = a * k * np.sinh(k * z) * np.cos(k * x)
    s._rates()
    s._acceleration()
    xs = np.arange(1.0, length - 1.0 + 1e-9, 0.2)
    basis = np.stack([np.ones_like(xs), np.cos(k * xs), np.cos(2 * k * xs)], axis=1)
    period = 2 * math.pi / omega
    ts, eta = [], []
    for i in range(periods * 20 + 1):
        s.advance_to(i * period / 20)
        p = s.particles
        lv = level_points(p.pos, p.mass / p.rho, p.group < 0, xs, 2, s.h, s.kernel.sigma, 0.1 * dx)
        eta.append(np.linalg.lstsq(basis, lv - depth, rcond=None)[0][1])
        ts.append(s.t)
    ts, eta = np.array(ts), np.array(eta)
    windows = [(ts >= n * period) & (ts < (n + 1) * period) for n in range(periods)]
    return np.array([abs(harmonic_amplitude(ts[w], eta[w], omega)) for w in windows])


def loss_per_period(amps):
    return 1.0 - math.exp(np.polyfit(np.arange(amps.size), np.log(amps), 1)[0])


def test_standing_wave_keeps_its_height_with_the_gradient_correction():
    """dx = 0.2 m (15 particles over the depth, the amplitude 0.75 dx), 4 periods: measured
    1.7 % a period with the correction, 12.6 % without (docs/stability.md)."""
    corrected = standing_wave(True)
    plain = standing_wave(False)
    assert loss_per_period(corrected) < 0.025, corrected
    assert loss_per_period(plain) > 0.06, plain
    assert corrected[0] > 0.8 * 0.15


def test_fade_and_full_out_of_order_name_the_key_and_value():
    scene = {"scene": {"name": "t", "dim": 2, "dx": 0.1, "end_time": 0.1},
             "domain": {"min": [-1, -1], "max": [2, 2]},
             "materials": [{"name": "water", "rho0": 1000.0}],
             "blocks": [{"name": "w", "kind": "box", "material": "water", "min": [0, 0], "max": [1, 1]}],
             "effects": {"gradient_correction": {"fade": 0.6, "full": 0.4}}}
    with pytest.raises(SceneError) as err:
        scene_from_dict(scene, "t.toml")
    msg = str(err.value)
    assert "t.toml" in msg and "gradient_correction" in msg and "full" in msg and "0.4" in msg, msg
    assert "gradient_correction" not in scene_from_dict({**scene, "effects": {}}, "t.toml").effects
