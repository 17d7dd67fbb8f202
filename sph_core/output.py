"""Run outputs: HDF5 snapshots and a monitor time series, each written atomically
(a temporary file in the same folder, then a rename), so a failing run never
leaves a half-written file and never loses what it had written."""
from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np

from sph_core.atomic import atomic_path_write


def write_h5(path: Path, datasets: dict, attrs: dict) -> None:
    def write(p):
        with h5py.File(p, "w") as f:
            for k, v in datasets.items():
                f.create_dataset(k, data=v)
            for k, v in attrs.items():
                f.attrs[k] = v
    atomic_path_write(path, write)


def level_probes(scene) -> dict:
    """{name: {kind, material, point}} of the scene's bed, scour and surface monitors."""
    return {m.name: {"kind": m.kind, "material": m.material, "point": list(m.point)}
            for m in scene.monitors if m.kind in ("bed", "scour", "surface")}


class RunWriter:
    """Snapshots under out/snapshots/ (and, with the scene's [output] vtk, as ParaView files
    out/vtk/*.vtp listed in out/particles.pvd), monitors in out/timeseries.h5."""

    def __init__(self, out: Path, scene_name: str, units: dict | None = None):
        """units: of the time series, by name, kept in timeseries.h5 (attribute "units", JSON)."""
        self.out = Path(out)
        self.units = units or {}
        self.out.mkdir(parents=True, exist_ok=True)
        self.scene_name = scene_name
        self.series: dict[str, list] = {"time": []}
        self.n_snapshots = 0
        self.last_time = None  # time of the latest snapshot
        self.vtk_entries: list[tuple[float, str]] = []  # (time, file) of the .vtp files written

    def snapshot(self, solver) -> Path:
        """Particle state ordered by original particle index, at the solver's time; phase
        is 0 water, 1 suspension, 2 soil (Solver.phase), and with the suspension model the
        soil concentration of eq. 16 is written too. Attributes name the soil materials and the
        scene's level probes (bed, scour, surface monitors: kind, material, point), for reports."""
        p, d = solver.particles, solver.dim
        order = np.argsort(p.ids) if np.any(np.diff(p.ids) < 0) else slice(None)  # gathered sets come sorted
        mu = solver.fields.mu_eff[order] if solver.fields.mu_eff.size else np.zeros(p.n)
        data = {
            "position": p.pos[order, :d], "velocity": p.vel[order, :d], "density": p.rho[order],
            "mass": p.mass[order],
            "pressure": solver.pressure()[order], "material": p.mat[order],
            "wall_group": p.group[order], "viscosity": mu, "phase": solver.phase()[order],
        }
        if solver.fields.conc.size:
            data["concentration"] = solver.fields.conc[order]
        attrs = {"time": solver.t, "step": solver.steps, "dx": solver.scene.dx, "dim": d,
                 "scene": self.scene_name,
                 "materials": json.dumps([m.name for m in solver.scene.materials]),
                 "soil_materials": json.dumps([m.name for m in solver.scene.materials if m.is_soil]),
                 "probes": json.dumps(level_probes(solver.scene)), "support": solver.h,
                 "wall_groups": json.dumps(solver.groups)}
        path = self.out / "snapshots" / f"snap_{self.n_snapshots:05d}.h5"
        write_h5(path, data, attrs)
        if solver.scene.vtk:
            from sph_core.vtk import PVD_NAME, write_pvd, write_vtp

            vtp = write_vtp(self.out / "vtk" / f"{path.stem}.vtp", data, d)
            self.vtk_entries.append((solver.t, f"vtk/{vtp.name}"))
            write_pvd(self.out / PVD_NAME, self.vtk_entries)
        self.n_snapshots += 1
        self.last_time = solver.t
        return path

    def sample(self, t: float, values: dict) -> None:
        self.series["time"].append(t)
        for k, v in values.items():
            self.series.setdefault(k, []).append(v)

    def records(self) -> dict:
        """What a resumed run needs of the writer (sph_core.checkpoint records): the time series,
        the snapshot count and the ParaView files' times and snapshot numbers."""
        return {**{f"series/{k}": v for k, v in self.series.items()}, "snapshots": [self.n_snapshots],
                "last_snapshot": [math.nan if self.last_time is None else self.last_time],
                "vtk_times": [t for t, _ in self.vtk_entries],
                "vtk_snapshots": [int(Path(f).stem[len("snap_"):]) for _, f in self.vtk_entries]}

    def restore(self, records: dict) -> None:
        """The writer as records() saw it."""
        self.series = {k[len("series/"):]: list(v) for k, v in records.items() if k.startswith("series/")}
        self.n_snapshots = int(records["snapshots"][0])
        last = float(records["last_snapshot"][0])
        self.last_time = None if math.isnan(last) else last
        self.vtk_entries = [(t, f"vtk/snap_{int(k):05d}.vtp")
                            for t, k in zip(records["vtk_times"], records["vtk_snapshots"])]

    def flush(self) -> None:
        data = {k: np.asarray(v, dtype=np.float64) for k, v in self.series.items()}
        write_h5(self.out / "timeseries.h5", data, {"scene": self.scene_name, "units": json.dumps(self.units)})


def read_timeseries(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        return {k: np.asarray(f[k]) for k in f}
