"""Solver behaviour: exact retry after save/restore, landing on a time, wall motion
and the thruster-jet source."""
import math

import numpy as np
import pytest

from sph_core import Solver, scene_from_dict


def tank(**extra):
    d = {"scene": {"name": "t", "dim": 2, "dx": 0.02, "end_time": 1.0},
         "domain": {"min": [-0.1, -0.1], "max": [1.1, 0.8]},
         "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3}],
         "blocks": [{"name": "water", "kind": "box", "material": "water", "min": [0, 0], "max": [1.0, 0.4]},
                    {"name": "tank", "kind": "tank", "material": "water", "wall": "tank",
                     "min": [0, 0], "max": [1.0, 0.6]}],
         "initial": {"hydrostatic_level": 0.4},
         "effects": {"gravity": {}, "viscosity": {}, "xsph": {}}}
    d.update(extra)
    return d


def snapshot(s):
    order = np.argsort(s.particles.ids)
    return s.particles.pos[order].copy(), s.particles.vel[order].copy(), s.particles.rho[order].copy()


def test_restore_state_replays_steps_bit_for_bit():
    s = Solver(scene_from_dict(tank(), "t"))
    for _ in range(10):
        s.step()
    saved = s.save_state()
    for _ in range(15):
        s.step()
    first = snapshot(s)
    t_first = s.t
    s.restore_state(saved)
    for _ in range(15):
        s.step()
    second = snapshot(s)
    assert s.t == t_first
    for a, b in zip(first, second):
        assert np.array_equal(a, b)


def test_advance_to_lands_exactly():
    s = Solver(scene_from_dict(tank(), "t"))
    s.advance_to(0.0123456)
    assert s.t == 0.0123456
    n = s.steps
    s.advance_to(0.0123456)
    assert s.steps == n


def test_rotating_wall_group_turns_rigidly():
    d = tank()
    d["blocks"].append({"name": "paddle", "kind": "box", "material": "water", "wall": "paddle",
                        "min": [0.45, 0.45], "max": [0.55, 0.55]})
    d["walls"] = [{"name": "paddle", "motion": "constant", "pivot": [0.5, 0.5], "omega": 2.0,
                   "velocity": [0.1, 0.0]}]
    s = Solver(scene_from_dict(d, "t"))
    p = s.particles
    sel = p.group == s.group_index("paddle")
    r0 = p.ref[sel] - np.array([0.5, 0.5, 0.0])
    s.advance_to(0.05)
    sel = p.group == s.group_index("paddle")  # particles were re-sorted
    r0 = s.particles.ref[sel] - np.array([0.5, 0.5, 0.0])
    pivot = np.array([0.5 + 0.1 * 0.05, 0.5, 0.0])
    rel = s.particles.pos[sel] - pivot
    ang = 2.0 * 0.05
    c, sn = math.cos(ang), math.sin(ang)
    expect = np.stack([c * r0[:, 0] - sn * r0[:, 1], sn * r0[:, 0] + c * r0[:, 1]], axis=1)
    assert np.allclose(rel[:, :2], expect, atol=1e-12)
    v = s.particles.vel[sel]
    assert np.allclose(v[:, 0], 0.1 - 2.0 * rel[:, 1], atol=1e-12)
    assert np.allclose(v[:, 1], 2.0 * rel[:, 0], atol=1e-12)


def test_jet_source_brings_fluid_to_the_jet_velocity():
    d = tank(sources=[{"name": "tunnel", "min": [0.3, 0.1], "max": [0.5, 0.2], "direction": [1.0, 0.0],
                       "speed": 2.0}])
    s = Solver(scene_from_dict(d, "t"))
    s.set_source_speed("tunnel", 1.5)
    assert s.v_max >= 2.0  # the source speed enters the speed of sound estimate
    for _ in range(30):
        s.step()
    p = s.particles
    fluid = p.group < 0
    inside = fluid & (p.pos[:, 0] > 0.3) & (p.pos[:, 0] < 0.5) & (p.pos[:, 1] > 0.1) & (p.pos[:, 1] < 0.2)
    assert inside.sum() > 10
    assert np.allclose(p.vel[inside, 0], 1.5) and np.allclose(p.vel[inside, 1], 0.0)
    # the jet pushes water downstream: net x-momentum of the fluid outside the region is positive
    assert np.sum(p.mass[fluid & ~inside] * p.vel[fluid & ~inside, 0]) > 0
    with pytest.raises(KeyError):
        s.set_source_speed("bow", 1.0)


def test_a_source_with_an_edge_band_blends_its_jet_in_across_its_faces():
    from sph_core.sources import impose_jets, jet_weight

    assert jet_weight(0.0, 0.0) == 1.0 and jet_weight(-1e-9, 0.0) == 0.0  # sharp: the seed's region
    assert jet_weight(0.0, 0.08) == 0.5 and jet_weight(-0.04, 0.08) == 0.0 and jet_weight(0.04, 0.08) == 1.0
    assert 0.5 < jet_weight(0.02, 0.08) < 1.0 and jet_weight(0.02, 0.08) + jet_weight(-0.02, 0.08) == 1.0
    # a row of particles across the 2D region 0 < x < 1 (z is not one of its axes), dx = 0.04, band 0.08
    x = np.arange(-0.1, 1.1, 0.04) + 0.02
    pos = np.zeros((x.size, 3))
    pos[:, 0] = x
    vel, acc = np.zeros_like(pos), np.ones_like(pos)
    lo, hi = np.array([[0.0, -1.0, 0.0]]), np.array([[1.0, 1.0, 0.0]])
    impose_jets(pos, vel, acc, np.full(x.size, -1, np.int32), lo, hi, np.array([[2.0, 0.0, 0.0]]), np.array([0.08]))
    w = np.array([jet_weight(min(xi, 1.0 - xi), 0.08) for xi in x])
    assert np.allclose(vel[:, 0], 2.0 * w) and np.allclose(acc[:, 0], 1.0 - w)
    assert np.all(vel[(x > 0.04) & (x < 0.96), 0] == 2.0) and np.all(vel[(x < -0.04) | (x > 1.04), 0] == 0.0)
    assert 0.0 < vel[np.argmin(np.abs(x + 0.02)), 0] < 1.0  # the first layer outside gets a little


def test_surface_monitor_finds_the_still_water_level():
    from sph_core.monitors import Monitors

    d = tank(monitors=[{"name": "eta", "kind": "surface", "material": "water", "point": [0.5]},
                       {"name": "dry", "kind": "surface", "point": [1.05]}])
    s = Solver(scene_from_dict(d, "t"))
    values = Monitors(s).values(0.0)
    assert values["eta"] == pytest.approx(0.4, abs=0.25 * 0.02)
    assert math.isnan(values["dry"])  # no water above a point beside the tank


def test_particles_leaving_the_domain_are_taken_out():
    d = tank()
    d["domain"] = {"min": [-0.1, -0.1], "max": [1.1, 0.62]}
    s = Solver(scene_from_dict(d, "t"))
    p = s.particles
    n = p.n
    top = np.flatnonzero(p.group < 0)[np.argmax(p.pos[p.group < 0, 1])]
    flung = p.ids[top]
    p.vel[top] = (0.0, 30.0, 0.0)  # thrown up out of the open tank
    saved = s.save_state()
    s.advance_to(0.02)
    assert s.removed == 1 and s.particles.n == n - 1
    assert flung not in s.particles.ids
    assert s.fields.acc.shape[0] == s.fields.p.shape[0] == s.neighbours.keys.shape[0] == n - 1
    assert np.all(np.isfinite(s.particles.vel))
    # a retried step starts from the full set again and takes the same one out
    s.restore_state(saved)
    assert s.particles.n == n and s.removed == 0
    s.advance_to(0.02)
    assert s.removed == 1 and s.particles.n == n - 1


def test_neighbour_lists_follow_the_particles_between_reorderings():
    """After steps in which the arrays were not put in cell order, every list still holds
    exactly the particles within h (those the passes sum over): all of them for a fluid
    particle, the fluid ones for a wall particle (generalised walls read only the fluid)."""
    column = tank()
    column["blocks"][0]["max"] = [0.4, 0.4]  # a dam break: particles change cells
    s = Solver(scene_from_dict(column, "t"))
    for _ in range(403):  # 403 % REORDER_EVERY != 0: the last sort left the arrays as they were
        s.step()
    assert not np.array_equal(s.neighbours.order, np.arange(s.particles.n))
    pos, movable = s.particles.pos, s.particles.movable
    assert s.walls_from_fluid
    for i in range(0, s.particles.n, 7):
        r2 = np.sum((pos - pos[i]) ** 2, axis=1)
        near = (r2 < s.h * s.h) if movable[i] else (r2 < s.h * s.h) & movable
        want = set(np.flatnonzero(near).tolist()) - {i}
        got = s.neighbours.pairs[s.neighbours.pair_start[i]:s.neighbours.pair_start[i] + s.neighbours.pair_count[i]]
        assert set(got.tolist()) == want and got.size == len(want)


def test_reordering_particles_by_cell_changes_nothing_but_round_off(monkeypatch):
    """Putting the arrays in cell order every step or every REORDER_EVERY steps sums the same
    pairs in another order: the same flow to round-off."""
    import sph_core.neighbours as solver_module

    runs = []
    for every in (1, solver_module.REORDER_EVERY):
        monkeypatch.setattr(solver_module, "REORDER_EVERY", every)
        column = tank()
        column["blocks"][0]["max"] = [0.4, 0.4]  # a dam break
        s = Solver(scene_from_dict(column, "t"))
        for _ in range(60):
            s.step()
        runs.append(snapshot(s))
    (pos1, vel1, rho1), (pos2, vel2, rho2) = runs
    assert np.abs(vel1).max() > 0.05  # the column collapses
    assert np.abs(pos1 - pos2).max() < 1e-12
    assert np.abs(vel1 - vel2).max() < 1e-9
    assert np.abs(rho1 - rho2).max() < 1e-9


def test_restore_between_reorderings_replays_bit_for_bit():
    """Saved while the arrays are not in cell order (the neighbour search reads the cells
    through the saved sort order): the replay after restoring is the same to the bit."""
    column = tank()
    column["blocks"][0]["max"] = [0.4, 0.4]
    s = Solver(scene_from_dict(column, "t"))
    for _ in range(403):
        s.step()
    assert not np.array_equal(s.neighbours.order, np.arange(s.particles.n))
    saved = s.save_state()
    for _ in range(15):  # across a reordering (step 410)
        s.step()
    first = snapshot(s)
    s.restore_state(saved)
    for _ in range(15):
        s.step()
    for a, b in zip(first, snapshot(s)):
        assert np.array_equal(a, b)


def test_particles_on_top_of_each_other_do_not_turn_the_state_to_nan():
    """Sand torn apart by a jet can clump (negative pressure) until two particles share a
    position to the last bit: r_ij / r is then 0 / 0 in every pair pass. Such a pair is not a
    neighbour pair (the kernel gradient is zero there); a run of the unberthing scene went to
    NaN at 22.7 s that way."""
    s = Solver(scene_from_dict(tank(), "t"))
    state = s.save_state()
    fluid = np.flatnonzero(state["movable"])
    state["pos"][fluid[1]] = state["pos"][fluid[0]]
    state["vel"][fluid[1]] = state["vel"][fluid[0]]
    s.restore_state(state)  # lists and rates at these positions
    for _ in range(5):
        s.step()
    assert s.non_finite() == 0


def test_reordering_keeps_the_no_slip_velocities_the_shift_reads(monkeypatch):
    """Couette case 2 (shifting, no-slip walls turning, extrapolated wall stress): the shift
    pass reads the walls' no-slip velocities after the sort, so the reordering must carry them;
    reordering every step and never give the same flow to round-off."""
    import sph_core.neighbours as solver_module
    from coupling.validation import couette

    runs = []
    for every in (1, 10 ** 9):
        monkeypatch.setattr(solver_module, "REORDER_EVERY", every)
        s = Solver(scene_from_dict(couette.scene_dict(0.0, 10.0, dx=0.05), "couette"))
        for _ in range(30):
            s.step()
        runs.append(snapshot(s))
    (pos1, vel1, _), (pos2, vel2, _) = runs
    assert np.abs(vel1).max() > 1.0  # the outer cylinder drives the oil
    assert np.abs(pos1 - pos2).max() < 1e-12
    assert np.abs(vel1 - vel2).max() < 1e-9
