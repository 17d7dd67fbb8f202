"""What a run will need, estimated before anything is allocated: particles (counted block by
block on the lattice, not built), peak memory, and steps from eq. 17 at the start: c = v_max /
mach (eq. 12; v_max as the scene gives it, else the fastest of free fall over the domain's
height, jets, block and wall speeds), the viscous limit with every material at its largest mu*
and the force limit of gravity. An upper bound on steps where viscosity or speed fall later."""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

from sph_core.integrator import CFL
from sph_core.scene import Scene

BYTES_BASE = 210e6  # interpreter, numpy, numba and the compiled kernels (docs/performance.md)
BYTES_PER_PARTICLE = {2: 500.0, 3: 700.0}  # peak RSS above the base at 1M particles, and a margin
MAX_STEPS = 10_000_000  # SPH steps of one run refused unless forced


@dataclass(frozen=True)
class Estimate:
    particles: int
    memory_bytes: float
    dt: float  # eq. 17 at the start [s]
    steps: int


def _cells(lo, hi, dx: float) -> int:
    return math.prod(max(0, int(round((b - a) / dx))) for a, b in zip(lo, hi))


def block_particles(block, dx: float, dim: int, folder: Path = Path(".")) -> int:
    """Particles of a block on the lattice, counted as sph_core.geometry places them (an hdf5
    block's file relative to `folder`, the scene file's)."""
    p = block.params
    if block.kind == "box":
        return _cells(p["min"], p["max"], dx)
    if block.kind == "tank":
        lo, hi, t = list(p["min"]), list(p["max"]), p["layers"] * dx
        if p["outer"]:
            lo, hi = [a + t for a in lo], [b - t for b in hi]
            if p["open_top"]:
                hi[-1] = p["max"][-1]
        outer_lo, outer_hi = [a - t for a in lo], [b + t for b in hi]
        if p["open_top"]:
            outer_hi[-1] = hi[-1]
        return _cells(outer_lo, outer_hi, dx) - _cells(lo, hi, dx)
    if block.kind == "polygon":
        x, y = zip(*p["vertices"])
        area = 0.5 * abs(sum(x[k] * y[k - 1] - x[k - 1] * y[k] for k in range(len(x))))
        return int(area / dx ** 2)
    if block.kind == "annulus":
        rings = int(round((p["r_outer"] - p["r_inner"]) / dx))
        disk = sum(max(1, round(2 * math.pi * (p["r_inner"] + (k + 0.5) * dx) / dx)) for k in range(rings))
        return disk * (int(round(p["length"] / dx)) if dim == 3 else 1)
    return hdf5_rows(block, folder)


def hdf5_rows(block, folder: Path) -> int:
    """Rows of an hdf5 block's dataset, read from its header; 0 where it cannot be read (building
    the particles says why)."""
    import h5py

    try:
        with h5py.File(folder / block.params["file"], "r") as f:
            return int(f[block.params["dataset"]].shape[0])
    except (OSError, KeyError, ValueError, TypeError, IndexError, AttributeError):
        return 0


def speed_scale(scene: Scene) -> float:
    """v_max of eq. 12 as the solver will take it, or an upper bound of it."""
    if scene.v_max is not None:
        return scene.v_max
    speeds = [abs(s.speed) for s in scene.sources] + [math.hypot(*b.velocity) for b in scene.blocks]
    speeds += [math.hypot(*w.velocity) for w in scene.walls if w.kind == "constant"]
    if "gravity" in scene.effects:
        g = math.hypot(*scene.effects["gravity"]["g"])
        lo, hi = scene.domain
        speeds.append(math.sqrt(2.0 * g * (hi[scene.dim - 1] - lo[scene.dim - 1])))
    return max([s for s in speeds if s > 0], default=1.0)


def estimate(scene: Scene, end_time: float | None = None) -> Estimate:
    """The estimate for `scene` run to end_time (default its own)."""
    n = sum(block_particles(b, scene.dx, scene.dim, Path(scene.source).parent) for b in scene.blocks)
    h = scene.support * scene.dx
    dt = h * scene.mach / speed_scale(scene)
    if "gravity" in scene.effects:
        dt = min(dt, math.sqrt(h / max(math.hypot(*scene.effects["gravity"]["g"]), 1e-300)))
    if "viscosity" in scene.effects:
        soil = "soil" in scene.effects
        nu = max((m.max_viscosity if soil and m.is_soil else m.viscosity) / m.rho0 for m in scene.materials)
        dt = min(dt, h * h / nu) if nu > 0 else dt
    dt *= CFL
    t_end = scene.end_time if end_time is None else end_time
    steps = int(math.ceil(t_end / dt)) if math.isfinite(t_end / dt) else MAX_STEPS * 10
    return Estimate(n, BYTES_BASE + BYTES_PER_PARTICLE[scene.dim] * n, dt, steps)


def physical_memory() -> float:
    """The machine's memory [bytes]."""
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def problem(estimates: list[Estimate], macro_steps: int | None = None) -> str | None:
    """Why a run of these estimates cannot go (more memory than the machine has, more steps than
    MAX_STEPS); None where it can."""
    memory, steps = sum(e.memory_bytes for e in estimates), max(e.steps for e in estimates)
    if memory > physical_memory():
        return f"needs about {memory / 1e9:.1f} GB of memory, the machine has {physical_memory() / 1e9:.1f} GB"
    if steps > MAX_STEPS:
        return f"would take about {steps:,} steps, more than {MAX_STEPS:,}"
    if macro_steps is not None and macro_steps > MAX_STEPS:
        return f"would take {macro_steps:,} macro steps, more than {MAX_STEPS:,}"
    return None
