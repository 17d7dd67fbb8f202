"""Off-screen pyvista renders of particle snapshots: particles coloured by phase (water,
suspension, soil, wall; seed figs. 11, 14) and velocity vectors of the fluid (fig. 15).
2D runs are drawn in the x-z plane, 3D runs in a perspective view from above."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from coupling.report.bed import Snapshot
from sph_core.atomic import atomic_path_write

WIDTH = 1600  # image width [px]
MAX_ARROWS = 2000  # velocity vectors drawn (every k-th fluid particle)
ARROW_SPACINGS = 3.0  # length of the fastest arrow, in spacings between drawn arrows
PHASES = ("water", "suspension", "soil", "wall")
COLOURS = ("#3a7dda", "#f0a030", "#8b5a2b", "#9a9a9a")


def _points(s: Snapshot) -> np.ndarray:
    pos = np.zeros((s.data["position"].shape[0], 3))
    pos[:, [0, 2] if s.dim == 2 else [0, 1, 2]] = s.data["position"]
    return pos


def _plotter(s: Snapshot, pos: np.ndarray):
    import pyvista as pv

    span = pos.max(axis=0) - pos.min(axis=0)
    wide, tall = (span[0], span[2]) if s.dim == 2 else (span[0], max(span[1], span[2]))
    height = int(np.clip(WIDTH * tall / max(wide, 1e-12), 300, WIDTH)) + 120
    p = pv.Plotter(off_screen=True, window_size=(WIDTH, height))
    p.set_background("white")
    size = 0.9 * WIDTH / max(wide, 1e-12) * s.dx * (1.0 if s.dim == 2 else 0.5)  # 3D: seen at a slant
    return p, max(1.0, size)


def _finish(p, s: Snapshot, path: Path, title: str) -> Path:
    p.add_text(title, font_size=10, color="black")
    if s.dim == 2:
        p.view_xz()
        p.enable_parallel_projection()
        p.reset_camera()
        lo, hi = np.array(p.bounds[::2]), np.array(p.bounds[1::2])
        w, h = p.window_size
        p.camera.parallel_scale = 0.53 * max(hi[2] - lo[2], (hi[0] - lo[0]) * h / w)
    else:
        p.enable_eye_dome_lighting()  # depth cues for a point cloud
        p.view_isometric()
        p.reset_camera()
    atomic_path_write(path, lambda f: p.screenshot(str(f)))
    p.close()
    return path


def phases(path: Path, s: Snapshot) -> Path:
    """Particles coloured by phase; walls grey."""
    import pyvista as pv

    pos = _points(s)
    label = np.where(s.data["wall_group"] >= 0, 3, s.data["phase"]).astype(float)
    cloud = pv.PolyData(pos)
    cloud["phase"] = label
    p, size = _plotter(s, pos)
    p.add_mesh(cloud, scalars="phase", cmap=list(COLOURS), clim=(-0.5, 3.5), point_size=size,
               style="points", show_scalar_bar=False)
    p.add_legend([[name, c] for name, c in zip(PHASES, COLOURS)], bcolor="white", size=(0.12, 0.16))
    return _finish(p, s, path, f"{path.stem}: t = {s.time:.3g} s")


def velocity(path: Path, s: Snapshot) -> Path:
    """Velocity vectors of every k-th fluid particle (at most MAX_ARROWS) over the particles."""
    import pyvista as pv

    pos = _points(s)
    fluid = np.flatnonzero(s.data["wall_group"] < 0)
    spacing = s.dx * max(1.0, fluid.size / MAX_ARROWS) ** (1 / s.dim)
    cells = np.floor(pos[fluid] / spacing).astype(np.int64)
    pick = fluid[np.unique(cells, axis=0, return_index=True)[1]]  # one particle per cell
    vel = np.zeros((pick.size, 3))
    vel[:, [0, 2] if s.dim == 2 else [0, 1, 2]] = s.data["velocity"][pick]
    speed = np.linalg.norm(vel, axis=1)
    arrows = pv.PolyData(pos[pick])
    arrows["velocity"] = vel
    arrows["speed [m/s]"] = speed
    vmax = float(speed.max()) if speed.size and speed.max() > 0 else 1.0
    glyphs = arrows.glyph(orient="velocity", scale="speed [m/s]", factor=ARROW_SPACINGS * spacing / vmax)
    p, size = _plotter(s, pos)
    p.add_mesh(pv.PolyData(pos), color="#ececec", point_size=size, style="points")
    p.add_mesh(glyphs, scalars="speed [m/s]", cmap="viridis", clim=(0.0, vmax),
               scalar_bar_args={"title": "speed [m/s]", "color": "black", "vertical": True,
                                 "position_x": 0.9, "position_y": 0.25, "height": 0.5, "width": 0.04})
    return _finish(p, s, path, f"{path.stem}: t = {s.time:.3g} s, one fluid particle per {spacing:.3g} m cell")
