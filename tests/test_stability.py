"""Hard cases stay numerically stable (`pytest -k stability`): each case runs coarse and checks
no NaN or inf, every material's density within 3 % of its rho0, the kinetic energy bounded (and
decaying where nothing drives the flow), no particle through a wall, none removed, and the time
step (eq. 17) never below a quarter of its acoustic and viscous limit at the start, after every
step (the coupled cases after every macro step). "Through a wall" is past its first layer of
particles (half a spacing behind its face). Where a case cannot hold the 3 % (the dam break's
impact), its docstring says which bound it holds and why."""
import math
from pathlib import Path

import numpy as np
import pytest

from coupling.component import Component, Port
from coupling.components import build_component
from coupling.connections import parse_connections
from coupling.master import Master, MasterSettings, SignalRecord
from coupling.sph_component import SPHComponent
from sph_core.cases import A, dambreak_dict
from sph_core.integrator import CFL
from sph_core.kernel import SUPPORT_PER_DX
from sph_core.physics.body_force.gravity import G
from sph_core.scene import scene_from_dict, wall_layers
from sph_core.schema import Table, read_toml
from sph_core.solver import Solver

T_IMPACT = 0.5  # [s]: the Martin & Moyce surge reaches the far wall (15 a) at 0.52 s
RHO_TOL = 0.03  # weakly compressible: |rho / rho0 - 1| [-]
DT_FLOOR = 0.25  # of the start's acoustic and viscous limit CFL min(h / c, h^2 / nu_max)
SCENES = Path(__file__).resolve().parents[1] / "scenes"


def dt_limit(s: Solver, mu_max: float = 0.0) -> float:
    """CFL min(h / c, h^2 rho_min / mu_max): eq. 17 without its acceleration term."""
    rho_min = min(s.eos.rho0) * (1 - RHO_TOL)
    nu = max(mu_max, max(m.viscosity for m in s.scene.materials)) / rho_min
    return CFL * min(s.h / s.eos.c, s.h * s.h / nu)


class Watch:
    """Checks a solver after every step: finite, density, dt; keeps the kinetic energy.
    rho_dev: the largest |rho / rho0 - 1| of the fluid particles that `where(solver)` selects
    (default all), rho_dev_all over all of them, outliers the largest fraction beyond RHO_TOL."""

    def __init__(self, solver: Solver, lo, hi, mu_max: float = 0.0, where=None):
        self.s, self.lo, self.hi, self.where = solver, np.asarray(lo), np.asarray(hi), where
        self.floor = DT_FLOOR * dt_limit(solver, mu_max)
        self.dt_min, self.rho_dev, self.rho_dev_all, self.outliers = math.inf, 0.0, 0.0, 0.0
        self.ke, self.v_max, self.history = [], 0.0, []

    def __call__(self, s: Solver) -> None:
        p = s.particles
        fl = p.group < 0
        self.dt_min = min(self.dt_min, s.stable_dt())
        dev = np.abs(p.rho / s.eos.rho0[p.mat] - 1.0)
        checked = fl if self.where is None else fl & self.where(s)
        if checked.any():
            self.rho_dev = max(self.rho_dev, float(dev[checked].max()))
        self.rho_dev_all = max(self.rho_dev_all, float(dev[fl].max()))
        self.outliers = max(self.outliers, float((dev[fl] > RHO_TOL).mean()))
        self.history.append((s.t, float(dev[fl].max())))
        v2 = (p.vel[fl] ** 2).sum(axis=1)
        self.ke.append(0.5 * float((p.mass[fl] * v2).sum()))
        self.v_now = float(np.sqrt(v2.max()))
        self.v_max = max(self.v_max, self.v_now)

    def check(self) -> None:
        s, p = self.s, self.s.particles
        fl = p.group < 0
        assert np.all(np.isfinite(p.pos)) and np.all(np.isfinite(p.vel)) and np.all(np.isfinite(p.rho))
        assert np.all(np.isfinite(self.ke)) and self.rho_dev < RHO_TOL, self.rho_dev
        assert self.dt_min >= self.floor, (self.dt_min, self.floor)
        x = p.pos[fl, : s.dim]
        assert s.removed == 0
        # not past the first layer of wall particles, half a spacing behind the wall's face
        gap = 0.5 * s.scene.dx
        assert np.all(x >= self.lo - gap) and np.all(x <= self.hi + gap), (x.min(axis=0), x.max(axis=0))


def box(name, material, lo, hi, wall=None, kind="box"):
    b = {"name": name, "kind": kind, "material": material, "min": list(lo), "max": list(hi)}
    return b | ({"wall": wall} if wall else {})


WATER_EFFECTS = {"gravity": {}, "viscosity": {}, "xsph": {}, "density_diffusion": {}}


def tank_at_rest(effects: dict, steps: int = 20_000, walls: str = "generalised"):
    """Still water 0.25 m deep in a 0.5 m tank (dx = 0.025 m), `steps` steps: the checked
    watch and the peak speed of each step over sqrt(g H)."""
    dx, width, depth = 0.025, 0.5, 0.25
    scene = scene_from_dict({
        "scene": {"name": "rest", "dim": 2, "dx": dx, "end_time": 100.0},
        "domain": {"min": [-0.1, -0.1], "max": [0.6, 0.5]},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3}],
        "blocks": [box("water", "water", (0, 0), (width, depth)),
                   box("tank", "water", (0, 0), (width, 1.4 * depth), "tank", "tank")],
        "initial": {"hydrostatic_level": depth}, "boundary": {"walls": walls},
        "effects": effects}, "rest")
    s = Solver(scene)
    watch = Watch(s, (0.0, 0.0), (width, 1.4 * depth))
    speeds = []
    for _ in range(steps):
        s.step()
        watch(s)
        speeds.append(watch.v_now)
    watch.check()
    return watch, np.array(speeds) / math.sqrt(G * depth)


def test_stability_tank_at_rest_for_20000_steps():
    """Still water, 20,000 steps (10 s). The free surface first adjusts (the corner particles at
    the walls sink by about a spacing, at up to 2.6 % of sqrt(g H) in the first 0.5 s, 1.05 %
    until 2 s); from 4,000 steps on spurious currents stay below 1 % of sqrt(g H), and they decay
    to 0.3 %. Without density diffusion the same tank blows up within 4 s (docs/stability.md)."""
    watch, speeds = tank_at_rest(WATER_EFFECTS)
    assert speeds.max() < 0.03
    assert speeds[4000:].max() < 0.01 and speeds[-5000:].max() < 0.005
    ke = np.array(watch.ke)
    assert ke[-5000:].max() < 0.5 * ke[:5000].max()  # decaying: nothing drives the water


def test_stability_tank_at_rest_with_the_seeds_dynamic_walls_stays_below_1_percent():
    """The same tank with the seed's walls (sec. 2.6, `[boundary] walls = "dynamic"`, as the
    hydrostatic case): no start-up transient at the corners, the peak speed stays below 1 % of
    sqrt(g H) at every one of the 20,000 steps (0.56 %, 0.32 % in the last 5,000), and the
    kinetic energy decays (its last peaks 0.59 of its first)."""
    watch, speeds = tank_at_rest(WATER_EFFECTS, walls="dynamic")
    assert speeds.max() < 0.01 and speeds[-5000:].max() < 0.005
    ke = np.array(watch.ke)
    assert ke[-5000:].max() < 0.8 * ke[:5000].max()


def test_stability_tank_at_rest_with_the_gradient_correction():
    """The same tank with the kernel gradient correction (the wave tank's): the surface adjusts
    at up to 2.7 % of sqrt(g H); from 4,000 steps on below 1 % (0.93 %), 0.80 % in the last
    5,000 steps: spurious currents decay more slowly than without it (0.3 %), but decay."""
    watch, speeds = tank_at_rest(WATER_EFFECTS | {"gradient_correction": {}})
    assert speeds.max() < 0.03 and speeds[4000:].max() < 0.01
    ke = np.array(watch.ke)
    assert ke[-5000:].max() < 0.9 * ke[:5000].max()


def soil_column(mu_max, gravity=True, tank=True, velocity=(0.0, 0.0)):
    dx = 0.02
    blocks = [box("sand", "sand", (0, 0), (0.2, 0.2)) | {"velocity": list(velocity)}]
    if tank:
        blocks.append(box("tank", "sand", (0, 0), (0.2, 0.3), "tank", "tank"))
    d = {"scene": {"name": "soil", "dim": 2, "dx": dx, "end_time": 1.0},
         "domain": {"min": [-0.1, -0.1], "max": [0.4, 0.4]},
         "materials": [{"name": "sand", "rho0": 1600.0, "viscosity": 1e-3, "friction_angle": 30.0,
                        "cohesion": 0.0, "max_viscosity": mu_max}],
         "blocks": blocks,
         "sound": {"v_max": 2.0},
         "effects": ({"gravity": {}} if gravity else {}) | {"viscosity": {}, "soil": {}}}
    if gravity:
        d["initial"] = {"hydrostatic_level": 0.2}
    return scene_from_dict(d, "soil")


def test_stability_soil_at_the_seed_max_viscosity():
    """A sand column at rest with mu_max = 12 kPa s: the viscous step limit rules and holds."""
    s = Solver(soil_column(12_000.0))
    watch = Watch(s, (0.0, 0.0), (0.2, 0.3), mu_max=12_000.0)
    for _ in range(3000):
        s.step()
        watch(s)
    watch.check()
    fl = s.particles.group < 0
    assert s.fields.mu_eff[fl].max() == pytest.approx(12_000.0)  # capped, and the cap sets dt
    assert watch.dt_min == pytest.approx(CFL * s.h ** 2 * s.particles.rho[fl].min() / 12_000.0, rel=0.05)
    pe = float((s.particles.mass[fl] * G).sum()) * 0.1  # the column's potential energy
    assert watch.v_max < 0.01 * math.sqrt(G * 0.2) and max(watch.ke) < 1e-5 * pe


def test_stability_soil_at_exactly_zero_strain_rate():
    """Sand translating rigidly, no gravity, no walls: eps = 0 exactly, eq. 14's (C + p tan phi) / |eps|
    is infinite, the viscosity is its cap, and the block keeps its velocity exactly."""
    s = Solver(soil_column(12_000.0, gravity=False, tank=False, velocity=(0.5, 0.0)))
    watch = Watch(s, (-1.0, -1.0), (2.0, 1.0), mu_max=12_000.0)
    for _ in range(200):
        s.step()
        watch(s)
    watch.check()
    p = s.particles
    assert np.all(s.fields.mu_eff == 12_000.0)
    assert np.array_equal(p.vel[:, 0], np.full(p.n, 0.5)) and np.all(p.vel[:, 1] == 0.0)


def test_stability_dambreak_impact_on_the_far_wall():
    """The Martin & Moyce surge hits the far wall, runs up and falls back (t = 1 s), with density
    diffusion. Until the impact every particle keeps +-3 %; the impact itself compresses the
    water at the wall by the water hammer v / c (10 % at c = 10 sqrt(2 g 2a)), so there the bound
    is 1.5 v_front / c, and at most 2 % of the particles are beyond +-3 % at any step."""
    eff = {"gravity": {}, "viscosity": {}, "xsph": {}, "density_diffusion": {}}
    s = Solver(scene_from_dict(dambreak_dict(A / 10, eff), "db"))
    watch = Watch(s, (0.0, 0.0), (15 * A, 3 * A + 0.5), where=lambda s: np.full(s.particles.n, s.t < T_IMPACT))
    front = []
    s.advance_to(1.0, on_step=lambda s: (watch(s), front.append(s.particles.vel[s.particles.group < 0, 0].max())))
    watch.check()
    p = s.particles
    fl = p.group < 0
    pe0 = float((p.mass[fl] * G).sum() * A)  # the column's potential energy above the floor
    assert max(watch.ke) < pe0  # energy bounded by what the fall released
    assert watch.rho_dev_all < 1.5 * max(front) / s.eos.c and watch.outliers <= 0.02
    assert np.all(p.pos[fl, 0] <= 15 * A) and s.t == 1.0
    assert (p.pos[fl, 0] > 14 * A).sum() > 0  # water reached the far wall


def test_stability_dambreak_impact_at_mach_0_03_keeps_every_particle_within_3_percent():
    """The same impact with the Mach number lowered to v_max / c = 0.03 ([sound] mach): the water
    hammer scales as v / c, so every particle keeps +-3 % at every step, through the impact
    (1.98 % measured; 10.1 % at the seed's 0.1, 3.4 % at 0.04), for 3.3x the steps."""
    eff = {"gravity": {}, "viscosity": {}, "xsph": {}, "density_diffusion": {}}
    d = dambreak_dict(A / 10, eff)
    d["sound"] = {"mach": 0.03}
    s = Solver(scene_from_dict(d, "db"))
    watch = Watch(s, (0.0, 0.0), (15 * A, 3 * A + 0.5))
    s.advance_to(1.0, on_step=watch)
    watch.check()  # rho within RHO_TOL for every fluid particle at every step
    p = s.particles
    fl = p.group < 0
    assert watch.rho_dev_all < RHO_TOL and watch.outliers == 0.0
    assert (p.pos[fl, 0] > 14 * A).sum() > 0  # the impact happened


def test_stability_jet_at_9_m_s_against_a_wall_over_an_erodible_bed():
    """The thruster source (seed sec. 4.1) blows at 9 m/s onto the left wall of a tank with a
    sand bed; the jet turns down onto the bed and up the wall (walls 5 m high: it rises about
    v^2 / 2g). As in scenes/unberthing (v_T = 8.8 m/s, v_max = 12 m/s), and the jet speed ramps
    up over 0.1 s as a ship's would. The safeguards: the source blends its jet in across a band
    of two spacings centred on its faces (`edge = 2`), and c = v_max / 0.07. Every particle then
    keeps +-3 % (1.8 % measured). Without them, the speed set across one spacing at the region's
    faces turned into density noise of up to 10.4 % there (c = v_max / 0.1; 6.6 % at 0.07; with
    the band at 0.1: 4.5 %), and a particle drawn into the intake reached 2.1 times the jet speed."""
    dx, v = 0.04, 9.0
    lo, hi = np.array([1.0, 0.4]), np.array([1.2, 0.56])
    scene = scene_from_dict({
        "scene": {"name": "jet", "dim": 2, "dx": dx, "end_time": 1.0},
        "domain": {"min": [-0.2, -0.2], "max": [2.2, 5.2]},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3},
                      {"name": "sand", "rho0": 1600.0, "viscosity": 1e-3, "friction_angle": 30.0,
                       "cohesion": 0.0, "max_viscosity": 1000.0}],
        "blocks": [box("bed", "sand", (0, 0), (2.0, 0.2)), box("water", "water", (0, 0.2), (2.0, 0.8)),
                   box("tank", "sand", (0, 0), (2.0, 5.0), "tank", "tank")],
        "sources": [{"name": "jet", "min": lo.tolist(), "max": hi.tolist(), "direction": [-1.0, 0.0],
                     "speed": v, "edge": 2.0}],
        "sound": {"v_max": 12.0, "mach": 0.07},
        "initial": {"hydrostatic_level": 0.8},
        "effects": {"gravity": {}, "viscosity": {}, "xsph": {}, "turbulence": {}, "soil": {},
                    "density_diffusion": {}}}, "jet")
    s = Solver(scene)
    watch = Watch(s, (0.0, 0.0), (2.0, 5.0), mu_max=1000.0)
    s.advance_to(1.0, on_step=watch, before_step=lambda s, dt: s.set_source_speed("jet", v * min(1.0, s.t / 0.1)))
    watch.check()  # every particle within RHO_TOL at every step
    p = s.particles
    fl = p.group < 0
    assert max(watch.ke) < 0.5 * p.mass[fl].sum() * v ** 2  # below all the fluid at the jet speed
    assert watch.v_max < 1.8 * v  # 1.47 v measured (2.1 v at a sharp source)
    assert (p.pos[fl, 1] > 0.8 + 0.1).sum() > 0  # the jet ran up the wall


def test_stability_water_on_soil_at_density_ratio_1_6_at_rest():
    """Water resting on a sand bed (rho_s / rho_w = 1.6), 1 s: no particle crosses the interface
    by more than a spacing, and the layers stay at rest."""
    dx, hs, hw, width = 0.01, 0.1, 0.1, 0.2
    s = Solver(scene_from_dict({
        "scene": {"name": "bed", "dim": 2, "dx": dx, "end_time": 1.0},
        "domain": {"min": [-0.05, -0.05], "max": [0.25, 0.3]},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3},
                      {"name": "sand", "rho0": 1600.0, "friction_angle": 30.0, "max_viscosity": 1000.0}],
        "blocks": [box("sand", "sand", (0, 0), (width, hs)), box("water", "water", (0, hs), (width, hs + hw)),
                   box("tank", "sand", (0, 0), (width, 1.2 * (hs + hw)), "tank", "tank")],
        "initial": {"hydrostatic_level": hs + hw},
        "effects": {"gravity": {}, "viscosity": {}, "xsph": {}, "soil": {}, "density_diffusion": {}}}, "bed"))
    watch = Watch(s, (0.0, 0.0), (width, 1.2 * (hs + hw)), mu_max=1000.0)
    s.advance_to(1.0, on_step=watch)
    watch.check()
    p = s.particles
    fl = p.group < 0
    z = p.pos[:, 1]
    sand, water = fl & (p.mat == 1), fl & (p.mat == 0)
    assert z[sand].max() < hs + dx and z[water].min() > hs - dx
    assert watch.v_max < 0.05 * math.sqrt(G * (hs + hw))
    ke = np.array(watch.ke)
    assert ke[-len(ke) // 4:].max() < ke[: len(ke) // 4].max()  # decaying


def scaled_tank(scale: float, dx: float) -> dict:
    """The wave tank (scenes/wave_tank/tank.toml) at a Froude scale: lengths x scale."""
    d = read_toml(SCENES / "wave_tank" / "tank.toml")
    f = scale ** 0.5
    d["scene"]["dx"] = dx
    d["domain"] = {k: [x * scale for x in v] for k, v in d["domain"].items()}
    for b in d["blocks"]:
        for key in ("min", "max", "vertices"):
            if key in b:
                b[key] = (np.asarray(b[key]) * scale).tolist()
    d["walls"][0]["pivot"] = [0.0, 0.0]
    d["sound"]["v_max"] *= f
    d["initial"]["hydrostatic_level"] *= scale
    damp = d["effects"]["damping"]
    damp.update(start=[x * scale for x in damp["start"]], end=[x * scale for x in damp["end"]], rate=damp["rate"] / f)
    d["monitors"] = [m | {"point": [m["point"][0] * scale]} for m in d["monitors"]]
    # walls as many particles thick as the tank's kernel support needs, not their scaled thickness
    t = wall_layers(d["scene"].get("support", SUPPORT_PER_DX)) * dx
    blocks = {b["name"]: b for b in d["blocks"]}
    blocks["floor"]["min"][1] = -t
    d["domain"]["min"][1] = -2 * t
    blocks["flap"]["min"][0] = -t
    (x0, _), (x1, z1), *_ = blocks["beach"]["vertices"]
    slope = z1 / (x1 - x0)
    blocks["beach"]["vertices"] = [[x0, 0.0], [x1, z1], [x1, z1 - t], [x0 + t / slope, 0.0]]
    blocks["floor"]["max"][0] = x0 + t / slope + t  # under the beach's lower edge: no gap
    return d


def test_stability_flap_paddle_for_20_periods_at_the_short_wave_steepness():
    """The short wave (H / L = 0.75 / 9.41) at 1:10 Froude scale, 20 periods, through the coupling,
    in the wave tank of scenes/wave_tank (with its gradient correction)."""
    scale, dx = 0.1, 0.03
    T, H, depth = 2.5 * scale ** 0.5, 0.75 * scale, 3.0 * scale
    solver = Solver(scene_from_dict(scaled_tank(scale, dx), "tank"))
    fluid = SPHComponent(solver, name="fluid")
    paddle = build_component("paddle", Table({"type": "paddle", "kind": "flap", "pivot": [0.0, 0.0],
                                              "ramp_periods": 2.0,
                                              "wave": {"depth": depth, "height": H, "period": T}}, "t"), SCENES)
    comps = {"paddle": paddle, "fluid": fluid}
    conns = parse_connections(["paddle.omega -> fluid.flap.omega", "paddle.velocity -> fluid.flap.velocity"],
                              comps, "t")
    steps = 20 * 40
    settings = MasterSettings(T / 40, steps, ("paddle", "fluid"), "gauss-seidel", "extrapolate", 0.0)
    lo = (-0.03 * 10 * scale, 0.0)  # the flap swings back by its stroke, less than 0.3 m at full scale
    watch = Watch(solver, lo, (6.1, 0.55))
    Master(comps, conns, settings).run(SignalRecord(conns), on_step=lambda t: watch(solver))
    watch.check()
    assert solver.t == pytest.approx(20 * T)
    ke = np.array(watch.ke)
    per = len(ke) // 20
    peaks = np.array([ke[k * per:(k + 1) * per].max() for k in range(20)])
    # the wave train fills the tank (peaks rise until about period 16: the waves keep their
    # height with the gradient correction), then the energy stays flat, not growing
    assert peaks[-3:].max() < 1.05 * peaks[-3:].min()
    train = 1000.0 * G * H ** 2 / 16 * 4.0  # linear waves' kinetic energy over the 4 m flat bed [J/m]
    assert peaks.max() < 3.0 * train  # measured 2.0 times it (27.6-28.0 J/m in the last periods)


class JumpShip(Component):
    """A stand-in ship whose velocity jumps from 0 to `jump` at t_jump (a large force arriving in
    one macro step) and that records the fluid's force on it."""

    def __init__(self, jump: float, t_jump: float):
        self.jump, self.t_jump, self.t, self.forces = jump, t_jump, 0.0, []

    def ports(self):
        return [Port("velocity", "m/s", "out", 1), Port("hydro_force", "N", "in", 1)]

    def initialise(self, t0: float) -> None:
        self.t = t0

    def set_inputs(self, values) -> None:
        self.forces.append(float(np.asarray(values["hydro_force"]).ravel()[0]))

    def advance(self, t: float, H: float) -> None:
        self.t = t + H

    def get_outputs(self):
        return {"velocity": np.array([self.jump if self.t >= self.t_jump else 0.0])}

    def save_state(self):
        return self.t

    def restore_state(self, state) -> None:
        self.t = state

    def finalise(self) -> None:
        pass


def test_stability_coupled_step_with_a_ship_velocity_jump():
    """The piston of tests/data/piston_tank.toml started impulsively at 0.15 of the scene's v_max:
    the water hammer compresses the water by dv / c (on top of the hydrostatic g H / c^2 at the
    bed), then calms; no particle passes the piston."""
    d = read_toml(Path(__file__).parent / "data" / "piston_tank.toml")
    solver = Solver(scene_from_dict(d, "piston"))
    jump = 0.15 * solver.v_max
    ship = JumpShip(jump, t_jump=0.05)
    comps = {"ship": ship, "sph": SPHComponent(solver, name="sph")}
    conns = parse_connections(["ship.velocity -> sph.piston.speed", "sph.piston.axial_force -> ship.hydro_force"],
                              comps, "t")
    watch = Watch(solver, (0.0, 0.0), (1.0, 0.5))  # the tank's inside, right of the piston's start
    Master(comps, conns, MasterSettings(0.01, 30, ("ship", "sph"), "gauss-seidel", "hold", 0.0)).run(
        SignalRecord(conns), on_step=lambda t: watch(solver))
    watch.check()
    p = solver.particles
    piston_x = p.pos[p.group == solver.group_index("piston"), 0].max()
    assert p.pos[p.group < 0, 0].min() > piston_x  # no water behind the piston face
    assert np.all(np.isfinite(ship.forces)) and max(map(abs, ship.forces)) > 0.0
    c, depth = solver.eos.c, d["initial"]["hydrostatic_level"]
    assert watch.rho_dev == pytest.approx(jump / c + G * depth / c ** 2, rel=0.3)


def test_stability_safeguards_each_matter(tmp_path):
    """`kolk study stability`: without density diffusion still water and the dam break blow up;
    without the wall safety net the dam break's water sits a spacing deep in the wall."""
    from coupling.validation import stability

    r = stability.run(out=tmp_path)["cases"]
    assert r["tank at rest, density diffusion"]["status"] == "stable"
    assert r["tank at rest, no density diffusion"]["status"].startswith("blew up")
    assert r["dam break, density diffusion"]["status"] == "stable"
    assert r["dam break, no density diffusion"]["status"].startswith("blew up")
    assert r["dam break, density diffusion"]["max_past_wall_spacings"] < 0.25
    assert r["dam break, no wall safety net"]["max_past_wall_spacings"] > 0.75
    assert (tmp_path / "stability.png").stat().st_size > 10_000
