"""Scenes: the TOML description of an SPH case, validated before any work starts.

Tables: [scene] (name, dim, dx, end_time, support, skin), [domain] (min, max), [sound] (v_max, mach),
[initial] (hydrostatic_level), [boundary] (walls, repulsion, wall_stress), [[materials]], [[blocks]],
[[walls]], [[sources]],
[effects.*], [output], [[monitors]]. Blocks: box, tank, polygon (2D, vertices), annulus,
hdf5; monitors: extent, pressure, surface, bed, scour (sph_core.monitors); effects: those of
sph_core.effects.TABLE. A material with a friction_angle [deg] (and optionally
cohesion [Pa], max_viscosity [Pa s]) is a soil material: eq. 14 sets its viscosity when
[effects.soil] is on. Loading rejects unknown keys, wrong types, impossible values and values
outside the documented ranges (the *_RANGE constants below, docs/scenes.md) with a one-line
SceneError naming the file, the key and the value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from sph_core.effects import parse_effects
from sph_core.kernel import SUPPORT_PER_DX
from sph_core.physics.eos.tait import MACH
from sph_core.physics.soil.mohr_coulomb import COHESION, MU_MAX
from sph_core.schema import REQUIRED, SceneError, Table, UsageError, bound_text, is_numbers, read_toml

BLOCK_KINDS = ("box", "tank", "polygon", "annulus", "hdf5")
MOTION_KINDS = ("fixed", "constant", "table", "external")
MONITOR_KINDS = ("extent", "pressure", "surface", "bed", "scour")
WALL_MODELS = ("generalised", "dynamic")  # see sph_core/walls.py
WALL_STRESSES = ("mean", "extrapolated")  # generalised walls' viscous stress, physics/wall_stress
WALL_LAYERS = 3  # wall thickness in particles: covers the support h = 2.4 dx
TANK_LAYERS_MAX = 100  # [[blocks]] layers: a tank wall at most this many particles thick (h <= 6 dx)
STANDARD_SERIES = ("time", "kinetic_energy", "max_speed", "dt", "steps")  # timeseries.h5 of every run
SUPPORT_RANGE = (2.0, 6.0)  # [scene] support: kernel support radius h / dx allowed
SKIN_MAX = 0.5  # [scene] skin: neighbour-list skin, at most this share of h
PERTURB_MAX = 0.01  # [scene] perturb: at most this share of dx (ensembles use 1e-6)
WALL_REPULSION = 0.75  # range of the wall safety net (interactions.momentum_pass) [spacings]

# Ranges of physical values (docs/scenes.md, "The ranges loading holds a scene to"): wide enough for
# any harbour or laboratory case, tight enough to refuse what cannot run. (low, high, unit, why);
# None: no bound that side.
RHO0_RANGE = (0.1, 3.0e4, "kg/m^3", "air 1.2 to the densest soil or ore ~ 5000 kg/m^3; 30000 leaves room")
VISCOSITY_RANGE = (0.0, 1.0e6, "Pa s", "water 1e-3, mud and bitumen up to ~ 1e5; "
                                       "beyond, the viscous step limit stalls any run")
FRICTION_RANGE = (0.0, 90.0, "degrees", "its tangent must be finite; real soils 15 to 50")  # 90 itself excluded
COHESION_RANGE = (0.0, 1.0e7, "Pa", "stiff clay ~ 2e5 Pa, weak rock a few MPa")
DX_RANGE = (1.0e-6, None, "m", "a micrometre; no continuum case is finer")  # and below the domain's smallest side
COORD_RANGE = (-1.0e6, 1.0e6, "m", "a harbour is kilometres; 1000 km leaves room")  # domain corners
END_TIME_RANGE = (None, 1.0e6, "s", "11.6 days; the seed's cases run 1 to 190 s")
OUTPUTS_MAX = 1_000_000  # end_time / snapshot_interval, / monitor_interval: outputs a run may write
SPEED_RANGE = (-1.0e3, 1.0e3, "m/s", "jets, surges and waves stay below ~ 30 m/s; 1000 leaves room")  # |velocity|
OMEGA_RANGE = (-1.0e3, 1.0e3, "rad/s", "~ 10,000 rpm; paddles and stirrers turn at a few rad/s")  # |angular velocity|
MACH_RANGE = (1.0e-3, MACH, "", "c = v_max / mach; below 0.001 only the time step shrinks")


def _range(t: Table, name: str, default: Any = REQUIRED, rng: tuple = (None, None, "", ""),
           positive: bool = False) -> float:
    """t.number within rng = (low, high, unit, why)."""
    low, high, unit, why = rng
    args = () if default is REQUIRED else (default,)
    return t.number(name, *args, min=low, max=high, positive=positive, unit=unit, why=why)


def _magnitude(t: Table, name: str, v, rng: tuple, what: str):
    """v (numbers) unless its magnitude exceeds rng's upper bound."""
    size = math.hypot(*v)
    if not size <= rng[1]:
        raise t.fail(name, list(v), f"its {what} {size:g} {rng[2]} " + bound_text("<=", *rng[1:]))
    return v


def dx_problem(dx: float, domain: tuple) -> str | None:
    """Why dx cannot resolve the domain (lower, upper), or None."""
    if dx < DX_RANGE[0]:
        return bound_text(">=", DX_RANGE[0], *DX_RANGE[2:])
    side = min(h - l for l, h in zip(*domain))
    if not dx < side:
        return f"must be smaller than the domain's smallest side, {side:g} m"
    return None


def outputs_problem(end_time: float, interval: float | None, what: str) -> str | None:
    """Why `interval` gives too many outputs up to end_time, or None."""
    if interval is None or end_time / interval <= OUTPUTS_MAX:
        return None
    return (f"{end_time / interval:.3g} {what} up to end_time = {end_time:g} s: a run writes at most "
            f"{OUTPUTS_MAX:,}")


@dataclass(frozen=True)
class Material:
    name: str
    rho0: float  # reference density [kg/m^3]
    viscosity: float  # dynamic viscosity mu [Pa s]
    friction_angle: float | None = None  # internal friction angle Phi [deg]; set = soil
    cohesion: float = COHESION  # Mohr-Coulomb cohesion C [Pa]
    max_viscosity: float = MU_MAX  # cap mu_max of eq. 14 [Pa s]

    @property
    def is_soil(self) -> bool:
        return self.friction_angle is not None


@dataclass(frozen=True)
class Block:
    name: str
    kind: str
    material: str
    wall: str | None  # wall group name, None for fluid
    key: str  # where it was declared, for messages
    params: dict = field(default_factory=dict)
    velocity: tuple = (0.0, 0.0, 0.0)  # initial velocity [m/s]


@dataclass(frozen=True)
class WallMotion:
    group: str
    kind: str  # fixed, constant, table, external
    pivot: tuple = (0.0, 0.0, 0.0)  # [m]
    velocity: tuple = (0.0, 0.0, 0.0)  # translation of the pivot [m/s]
    omega: tuple = (0.0, 0.0, 0.0)  # angular velocity [rad/s]
    times: tuple = ()  # for kind = "table" [s]
    velocities: tuple = ()  # per time, (vx, vy, vz)
    omegas: tuple = ()  # per time, (ox, oy, oz)
    axis: tuple | None = None  # external: unit direction of a scalar speed port


@dataclass(frozen=True)
class Source:
    """A momentum-source region (the thruster tunnel of seed sec. 4.1): fluid inside
    is brought to `speed` along `direction` within each step."""
    name: str
    lower: tuple  # box corner [m]
    upper: tuple  # box corner [m]
    direction: tuple  # unit vector of the jet
    speed: float = 0.0  # initial jet speed [m/s], usually set by the coupling
    group: str | None = None  # wall group whose translation the region follows
    edge: float = 0.0  # width of the band across the faces where the jet blends in [spacings]


@dataclass(frozen=True)
class Monitor:
    name: str
    kind: str
    material: str | None
    axis: int = 0
    point: tuple = ()
    region: tuple | None = None  # (lower, upper) box


@dataclass(frozen=True)
class Scene:
    source: str
    name: str
    dim: int
    dx: float
    end_time: float
    domain: tuple  # (lower, upper), each dim numbers
    materials: tuple
    blocks: tuple
    walls: tuple
    effects: dict  # effect name -> parameters
    monitors: tuple
    v_max: float | None = None  # for c = 10 v_max; estimated when None
    hydrostatic_level: float | None = None
    snapshot_interval: float | None = None
    monitor_interval: float | None = None
    description: str = ""
    sources: tuple = ()  # momentum-source regions
    wall_model: str = "generalised"  # [boundary] walls: "generalised" or "dynamic"
    vtk: bool = False  # [output] vtk: snapshots also as ParaView .vtp files with a .pvd series
    wall_repulsion: float = WALL_REPULSION  # [boundary] repulsion: range of the wall safety net [spacings], 0 off
    wall_stress: str = "mean"  # [boundary] wall_stress: "mean" (Shepard) or "extrapolated" from the fluid
    mach: float = MACH  # [sound] mach: v_max / c, at most 0.1 (eq. 12)
    support: float = SUPPORT_PER_DX  # [scene] support: kernel support radius h in spacings
    skin: float = 0.0  # [scene] skin: lists reach (1 + skin) h, kept until a particle moves skin h / 2
    checkpoint_every: float | None = None  # [output] checkpoint_every: wall seconds between checkpoints
    perturb: float = 0.0  # [scene] perturb: start positions of fluid particles moved by up to this share of dx
    perturb_seed: int = 0  # [scene] perturb_seed: of that random perturbation

    def material_index(self, name: str) -> int:
        return [m.name for m in self.materials].index(name)

    def with_overrides(self, dx: float | None = None, end_time: float | None = None,
                       vtk: bool | None = None) -> "Scene":
        s = self if vtk is None else replace(self, vtk=vtk)
        if dx is not None:
            why = "must be > 0" if not dx > 0 else dx_problem(dx, self.domain)
            if why:
                raise UsageError(f"{self.source}: --dx = {dx!r}: {why}")
            s = replace(s, dx=float(dx))
        if end_time is not None:
            why = "must be > 0" if not end_time > 0 else (
                bound_text("<=", *END_TIME_RANGE[1:]) if end_time > END_TIME_RANGE[1] else
                outputs_problem(end_time, s.snapshot_interval, "snapshots ([output] snapshot_interval)") or
                outputs_problem(end_time, s.monitor_interval, "monitor records ([output] monitor_interval)"))
            if why:
                raise UsageError(f"{self.source}: --until = {end_time!r}: {why}")
            s = replace(s, end_time=float(end_time))
        return s


def load_scene(path: str | Path, overrides=()) -> Scene:
    """The scene of a TOML file, with (dotted path, value) overrides applied first (sph_core.overrides)."""
    data = read_toml(path)
    if overrides:
        from sph_core.overrides import apply_all

        data = apply_all(data, overrides, str(path))
    return scene_from_dict(data, str(path))


def _material(m: Table) -> Material:
    mat = Material(m.string("name"), _range(m, "rho0", rng=RHO0_RANGE, positive=True),
                   _range(m, "viscosity", 0.0, VISCOSITY_RANGE))
    phi = _range(m, "friction_angle", None, FRICTION_RANGE)
    if phi is None:
        for key in ("cohesion", "max_viscosity"):
            if m.has(key):
                raise m.fail(key, m.raw(key), "only for a soil material: give friction_angle too")
    else:
        if not phi < FRICTION_RANGE[1]:
            raise m.fail("friction_angle", m.raw("friction_angle"), f"must be < 90 degrees ({FRICTION_RANGE[3]})")
        mat = replace(mat, friction_angle=phi, cohesion=_range(m, "cohesion", COHESION, COHESION_RANGE),
                      max_viscosity=_range(m, "max_viscosity", MU_MAX, VISCOSITY_RANGE, positive=True))
    m.done()
    return mat


def wall_layers(support: float) -> int:
    """Particle layers a wall needs to cover a kernel support of `support` spacings (at least
    WALL_LAYERS): the default thickness of tank blocks."""
    return max(WALL_LAYERS, math.ceil(support - 1e-9))


def _block(b: Table, dim: int, materials: list[str], layers: int = WALL_LAYERS) -> Block:
    kind = b.string("kind", choices=BLOCK_KINDS)
    material = b.string("material")
    if material not in materials:
        raise b.fail("material", material, f"no such material (defined: {', '.join(materials)})")
    params: dict[str, Any] = {}
    if kind in ("box", "tank"):
        lo, hi = b.vector("min", dim), b.vector("max", dim)
        for k in range(dim):
            if not hi[k] > lo[k]:
                raise b.fail("max", list(hi), f"must exceed min = {list(lo)} in every coordinate")
        params.update(min=lo, max=hi)
        if kind == "tank":
            params["layers"] = b.integer("layers", layers, min=1, max=TANK_LAYERS_MAX)
            params["open_top"] = b.boolean("open_top", True)
            params["outer"] = b.boolean("outer", False)
    elif kind == "polygon":
        params["vertices"] = _vertices(b, dim)
    elif kind == "annulus":
        params["center"] = b.vector("center", dim)
        params["r_inner"] = b.number("r_inner", 0.0, min=0.0)
        params["r_outer"] = b.number("r_outer", positive=True)
        if params["r_outer"] <= params["r_inner"]:
            raise b.fail("r_outer", params["r_outer"], f"must exceed r_inner = {params['r_inner']}")
        params["length"] = b.number("length", positive=True) if dim == 3 else 0.0
    else:
        params["file"], params["dataset"] = _hdf5_names(b)
    wall = b.string("wall", None)
    vel = _magnitude(b, "velocity", b.vector("velocity", dim, [0.0] * dim), SPEED_RANGE, "speed")
    block = Block(b.string("name", b.path), kind, material, wall, b.path, params,
                  tuple(vel) + (0.0,) * (3 - dim))
    if kind == "tank" and wall is None:
        raise b.fail("wall", None, "a tank is a wall block: give it a wall group name")
    b.done()
    return block


def _hdf5_names(b: Table) -> tuple[str, str]:
    """file and dataset of an hdf5 block; the file is read when the particles are built."""
    file, dataset = b.string("file"), b.string("dataset", "position")
    if not file.strip():
        raise b.fail("file", file, "expected the path of an HDF5 file, relative to the scene file")
    if not dataset.strip("/ "):
        raise b.fail("dataset", dataset, "expected the path of a dataset in the file, e.g. 'position'")
    return file, dataset


def _vertices(b: Table, dim: int) -> tuple:
    """[[x, z], ...] of a 2D polygon: three or more distinct points, not all on a line."""
    v = b.raw("vertices")
    if dim != 2:
        raise b.fail("kind", "polygon", "polygon blocks are 2D (dim = 2)")
    if not (isinstance(v, list) and len(v) >= 3 and all(is_numbers(x, 2) for x in v)):
        raise b.fail("vertices", v, "expected a list of three or more [x, z] points")
    x, z = (np.array([p[k] for p in v], float) for k in (0, 1))
    area = 0.5 * abs(np.dot(x, np.roll(z, -1)) - np.dot(z, np.roll(x, -1)))
    if not area > 0.0:
        raise b.fail("vertices", v, "the polygon encloses no area")
    return tuple(tuple(float(c) for c in p) for p in v)


def _pad(v, dim):
    return tuple(v) + (0.0,) * (3 - dim)


def _omega(w: Table, key: str, dim: int, default):
    """Angular velocity: a number (about z) in 2D, a 3-vector in 3D."""
    if dim == 2:
        return (0.0, 0.0, _range(w, key, default, OMEGA_RANGE))
    return _magnitude(w, key, w.vector(key, 3, [0.0, 0.0, default]), OMEGA_RANGE, "angular speed")


def _wall(w: Table, dim: int) -> WallMotion:
    name = w.string("name")
    kind = w.string("motion", "fixed", choices=MOTION_KINDS)
    pivot = _pad(w.vector("pivot", dim, [0.0] * dim), dim)
    m = WallMotion(name, kind, pivot)
    if kind == "external" and w.has("axis"):
        a = w.vector("axis", dim)
        norm = sum(x * x for x in a) ** 0.5
        if norm == 0:
            raise w.fail("axis", list(a), "must not be zero")
        m = replace(m, axis=_pad([x / norm for x in a], dim))
    if kind == "constant":
        vel = _magnitude(w, "velocity", w.vector("velocity", dim, [0.0] * dim), SPEED_RANGE, "speed")
        m = replace(m, velocity=_pad(vel, dim), omega=_omega(w, "omega", dim, 0.0))
    elif kind == "table":
        times = w.raw("times")
        if not is_numbers(times) or len(times) < 2 or any(b <= a for a, b in zip(times, times[1:])):
            raise w.fail("times", times, "expected at least two increasing times")
        vels = w.raw("velocities", [[0.0] * dim] * len(times))
        omg = w.raw("omegas", [0.0 if dim == 2 else [0.0] * 3] * len(times))
        if not isinstance(vels, list) or len(vels) != len(times) or not all(is_numbers(v, dim) for v in vels):
            raise w.fail("velocities", vels, f"expected {len(times)} lists of {dim} numbers")
        ok = is_numbers(omg) if dim == 2 else isinstance(omg, list) and all(is_numbers(o, 3) for o in omg)
        if not ok or len(omg) != len(times):
            raise w.fail("omegas", omg, f"expected {len(times)} {'numbers' if dim == 2 else 'lists of 3 numbers'}")
        for key, rows, rng, what in (("velocities", vels, SPEED_RANGE, "speed"),
                                     ("omegas", omg, OMEGA_RANGE, "angular speed")):
            for k, v in enumerate(rows):
                size = math.hypot(*(v if isinstance(v, list) else [v]))
                if not size <= rng[1]:
                    raise w.fail(key, rows, f"row {k}: its {what} {size:g} {rng[2]} " + bound_text("<=", *rng[1:]))
        omegas = tuple((0.0, 0.0, float(o)) if dim == 2 else tuple(map(float, o)) for o in omg)
        m = replace(m, times=tuple(map(float, times)),
                    velocities=tuple(_pad(map(float, v), dim) for v in vels), omegas=omegas)
    w.done()
    return m


def _source(t: Table, dim: int, groups: set) -> Source:
    lo, hi = t.vector("min", dim), t.vector("max", dim)
    if any(not b > a for a, b in zip(lo, hi)):
        raise t.fail("max", list(hi), f"must exceed min = {list(lo)}")
    d = t.vector("direction", dim)
    norm = sum(x * x for x in d) ** 0.5
    if norm == 0:
        raise t.fail("direction", list(d), "must not be zero")
    group = t.string("group", None)
    if group is not None and group not in groups:
        raise t.fail("group", group, f"no block has wall = {group!r}")
    src = Source(t.string("name"), _pad(lo, dim), _pad(hi, dim), _pad([x / norm for x in d], dim),
                 _range(t, "speed", 0.0, SPEED_RANGE),
                 group, t.number("edge", 0.0, min=0.0))
    t.done()
    return src


def _monitor_name(t: Table, taken: dict) -> str:
    """A monitor's name: a dataset name in timeseries.h5 (and a port of a coupled SPH component),
    unique and clear of the series every run writes. `taken`: names so far -> their keys."""
    name = t.name("name")
    why = None
    if name in STANDARD_SERIES:
        why = f"is a series every run writes to timeseries.h5 (reserved: {', '.join(STANDARD_SERIES)})"
    elif name in taken:
        why = f"{taken[name]} has this name already"
    if why:
        raise t.fail("name", name, why)
    taken[name] = t.path
    return name


def _monitor(t: Table, dim: int, materials: list[str], taken: dict) -> Monitor:
    kind = t.string("kind", choices=MONITOR_KINDS)
    mat = t.string("material", None)
    if mat is not None and mat not in materials:
        raise t.fail("material", mat, f"no such material (defined: {', '.join(materials)})")
    m = Monitor(_monitor_name(t, taken), kind, mat)
    if kind == "extent":
        axis = t.integer("axis", min=0)
        if axis >= dim:
            raise t.fail("axis", axis, f"must be < dim = {dim}")
        region = None
        if t.has("region_min") or t.has("region_max"):
            region = (t.vector("region_min", dim), t.vector("region_max", dim))
        m = replace(m, axis=axis, region=region)
    elif kind in ("surface", "bed", "scour"):
        m = replace(m, point=t.vector("point", dim - 1))  # horizontal coordinates
        if kind != "surface" and mat is None:
            raise t.fail("material", None, f"a {kind} monitor needs the soil material whose top it finds")
    else:
        m = replace(m, point=t.vector("point", dim))
    t.done()
    return m


def scene_from_dict(data: dict, source: str = "<scene>") -> Scene:
    root = Table(data, source)
    s = root.table("scene")
    dim = s.integer("dim")
    if dim not in (2, 3):
        raise s.fail("dim", dim, "must be 2 or 3")
    name = s.name("name")
    dx = s.number("dx", positive=True)
    end_time = _range(s, "end_time", rng=END_TIME_RANGE, positive=True)
    description = s.string("description", "")
    support = s.number("support", SUPPORT_PER_DX)
    if not SUPPORT_RANGE[0] <= support <= SUPPORT_RANGE[1]:
        raise s.fail("support", support, f"must be within {SUPPORT_RANGE[0]} to {SUPPORT_RANGE[1]} spacings")
    skin = s.number("skin", 0.0, min=0.0, max=SKIN_MAX)
    perturb = s.number("perturb", 0.0, min=0.0, max=PERTURB_MAX, why="a perturbation for ensembles, not a new lattice")
    seed = s.integer("perturb_seed", 0, min=0)
    s.done()

    d = root.table("domain")
    lo, hi = d.vector("min", dim), d.vector("max", dim)
    for key, v in (("min", lo), ("max", hi)):
        if not all(COORD_RANGE[0] <= x <= COORD_RANGE[1] for x in v):
            raise d.fail(key, list(v), f"each coordinate must be within {COORD_RANGE[0]:g} to {COORD_RANGE[1]:g} m "
                                       f"({COORD_RANGE[3]})")
    if any(not h > l for l, h in zip(lo, hi)):
        raise d.fail("max", list(hi), f"must exceed min = {list(lo)}")
    d.done()
    why = dx_problem(dx, (lo, hi))
    if why:
        raise s.fail("dx", s.raw("dx"), why)

    materials = []
    for m in root.tables("materials"):
        materials.append(_material(m))
    names = [m.name for m in materials]
    if not materials:
        raise SceneError(f"{source}: materials: at least one [[materials]] table is needed")
    if len(set(names)) != len(names):
        raise SceneError(f"{source}: materials: duplicate names {names}")

    blocks = tuple(_block(b, dim, names, wall_layers(support)) for b in root.tables("blocks"))
    if not any(b.wall is None for b in blocks):
        raise SceneError(f"{source}: blocks: no fluid block (every block is a wall)")
    walls = tuple(_wall(w, dim) for w in root.tables("walls"))
    groups = {b.wall for b in blocks if b.wall is not None}
    for k, w in enumerate(walls):
        if w.group not in groups:
            raise SceneError(f"{source}: walls[{k}].name = {w.group!r}: no block has wall = {w.group!r}")

    snd = root.table("sound", None)
    v_max = None
    mach = MACH
    if snd is not None:
        v_max = _range(snd, "v_max", None, (None, *SPEED_RANGE[1:]), positive=True)
        mach = snd.number("mach", MACH, positive=True, min=MACH_RANGE[0], why=MACH_RANGE[3])
        if mach > MACH:
            raise snd.fail("mach", mach, f"must be <= {MACH}: the weakly compressible model needs M <= 0.1 "
                                         "(seed eq. 12)")
        snd.done()
    bnd = root.table("boundary", None)
    wall_model = "generalised"
    repulsion = WALL_REPULSION
    wall_stress = "mean"
    if bnd is not None:
        wall_model = bnd.string("walls", wall_model, choices=WALL_MODELS)
        repulsion = bnd.number("repulsion", repulsion)
        if not 0.0 <= repulsion < 1.0:
            raise bnd.fail("repulsion", repulsion, "must be in [0, 1) spacings (0: off)")
        wall_stress = bnd.string("wall_stress", wall_stress, choices=WALL_STRESSES)
        if wall_stress != "mean" and wall_model != "generalised":
            raise bnd.fail("wall_stress", wall_stress, 'needs walls = "generalised"')
        bnd.done()
    ini = root.table("initial", None)
    level = None
    if ini is not None:
        level = ini.number("hydrostatic_level")
        ini.done()

    effects = parse_effects(root.table("effects", None), dim, materials, source)
    if wall_stress != "mean" and "viscosity" not in effects:
        raise SceneError(f"{source}: boundary.wall_stress = {wall_stress!r}: needs [effects.viscosity] "
                         "(the stress it extrapolates)")
    out = root.table("output", None)
    snap = mon = every = None
    vtk = False
    if out is not None:
        snap = out.number("snapshot_interval", None, positive=True)
        mon = out.number("monitor_interval", None, positive=True)
        vtk = out.boolean("vtk", False)
        every = out.number("checkpoint_every", None, positive=True)
        for key, value, what in (("snapshot_interval", snap, "snapshots"), ("monitor_interval", mon, "monitor records")):
            why = outputs_problem(end_time, value, what)
            if why:
                raise out.fail(key, out.raw(key), why)
        out.done()
    taken: dict[str, str] = {}
    monitors = tuple(_monitor(t, dim, names, taken) for t in root.tables("monitors"))
    sources = tuple(_source(t, dim, groups) for t in root.tables("sources"))
    if len({x.name for x in sources}) != len(sources):
        raise SceneError(f"{source}: sources: duplicate names {[x.name for x in sources]}")
    root.done()
    return Scene(source, name, dim, dx, end_time, (lo, hi), tuple(materials), blocks, walls,
                 effects, monitors, v_max, level, snap, mon, description, sources, wall_model, vtk,
                 repulsion, wall_stress, mach, support, skin, every, perturb, seed)
