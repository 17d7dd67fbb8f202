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
    """Datasets (a name may hold "/") and attributes to an HDF5 file, atomically. A dataset may be
    a callable giving it, called just before it is written (a gather over MPI ranks: one array
    in memory at a time)."""
    def write(p):
        with h5py.File(p, "w") as f:
            for k, v in datasets.items():
                f.create_dataset(k, data=v() if callable(v) else v)
            for k, v in attrs.items():
                f.attrs[k] = v
    atomic_path_write(path, write)


def level_probes(scene) -> dict:
    """{name: {kind, material, point}} of the scene's bed, scour and surface monitors."""
    return {m.name: {"kind": m.kind, "material": m.material, "point": list(m.point)}
            for m in scene.monitors if m.kind in ("bed", "scour", "surface")}


def snapshot_columns(solver) -> dict:
    """A snapshot's datasets as callables, one array each, in particle-id order
    (gather.in_id_order: on several MPI ranks collective, gathered on rank 0)."""
    from sph_core.distributed.gather import in_id_order

    p, d, n, f = solver.particles, solver.dim, solver.owned(), solver.fields
    columns = {
        "position": lambda: p.pos[:n, :d], "velocity": lambda: p.vel[:n, :d], "density": lambda: p.rho[:n],
        "mass": lambda: p.mass[:n], "pressure": lambda: solver.pressure()[:n], "material": lambda: p.mat[:n],
        "wall_group": lambda: p.group[:n], "viscosity": lambda: f.mu_eff[:n] if f.mu_eff.size else np.zeros(n),
        "phase": lambda: solver.phase()[:n],
    }
    if f.conc.size:
        columns["concentration"] = lambda: f.conc[:n]
    return in_id_order(solver, columns)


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
        d = solver.dim
        data = snapshot_columns(solver)
        if solver.scene.vtk:
            data = {k: get() for k, get in data.items()}  # a ParaView file takes them all at once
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
