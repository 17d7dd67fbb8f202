"""Bed level from a run's particle snapshots: a profile along x (2D) or a topography grid over
(x, y) (3D) at every snapshot, the top of the soil materials by sph_core.levels (the 1/2 level of
the kernel-summed soil volume fraction; accurate to about a quarter spacing on a bed that is flat
over the kernel support, blurred over h = 2.4 dx). Where a point had a bed at the first
snapshot and none later (the level nan there: eroded down to the fixed floor), or a level read
below the floor (a last sparse layer of grains), the level is the floor's top (floor_level of
the soil at the first snapshot: half a spacing below its lowest mobile particle, as the scour
monitors read it, sph_core.monitors), so the scour there is the depth to the floor; such points
are marked at_floor. Points without a bed at the first snapshot stay nan.
Saved, with those filled values, as <snapshots' folder>/bed/bed.h5 (with the at_floor mask, 1
where filled, and the floor's top, attribute floor_m) and one CSV per snapshot time."""
from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sph_core.atomic import atomic_write_text
from sph_core.h5read import attribute, dataset, listing, open_h5
from sph_core.kernel import normalisation
from sph_core.levels import at_floor, floor_level, level_points
from sph_core.monitors import LEVEL_STEP
from sph_core.output import write_h5
from sph_core.schema import SceneError

SPACING_2D = 1.0  # profile point spacing, in particle spacings
SPACING_3D = 2.0  # topography grid spacing, in particle spacings
METHOD = ("top of the soil materials: where the kernel-summed soil volume fraction sum_j V_j W "
          "falls to 1/2 along the vertical (sph_core.levels); blurred over h = 2.4 dx")


@dataclass
class Snapshot:
    path: Path
    time: float
    dim: int
    dx: float
    h: float
    data: dict
    materials: list
    soil: list  # names of the soil materials
    probes: dict  # level probes of the scene: {name: {kind, material, point}}
    groups: list


SNAPSHOT_DATASETS = ("position", "velocity", "material", "wall_group", "phase")  # what a report reads


def read_snapshot(path: Path) -> Snapshot:
    """A snapshot of sph_core.output.RunWriter; a damaged or incomplete one is a one-line SceneError."""
    with open_h5(path, "snapshot") as f:
        data = {k: _array(path, f, k) for k in f}
        missing = [k for k in SNAPSHOT_DATASETS if k not in data]
        if missing:
            raise SceneError(f"{path}: snapshot lacks dataset {missing[0]!r} ({listing(f)})")
        dim, dx, t = (_number(path, f, k) for k in ("dim", "dx", "time"))
        if dim not in (2, 3) or not dx > 0:
            raise SceneError(f"{path}: snapshot attributes dim = {dim:g}, dx = {dx:g}: expected dim 2 or 3, dx > 0")
        support = _number(path, f, "support", 2.4 * dx)
        lists = (_json(path, f, "materials", None, list), _json(path, f, "soil_materials", "[]", list),
                 _json(path, f, "probes", "{}", dict), _json(path, f, "wall_groups", "[]", list))
    _check_shapes(path, data, int(dim))
    _check_names(path, *lists[:3])
    return Snapshot(Path(path), t, int(dim), dx, support, data, *lists)


def _array(path: Path, f, name: str) -> np.ndarray:
    ds = dataset(f, name, "snapshot")
    if ds.dtype.kind not in "biuf":
        raise SceneError(f"{path}: snapshot dataset {name!r} holds {ds.dtype} data, expected numbers")
    return np.asarray(ds)


def _number(path: Path, f, name: str, default=None) -> float:
    v = attribute(f, name, "snapshot", default)
    try:
        x = float(v)
    except (TypeError, ValueError):
        x = math.nan
    if not math.isfinite(x):
        raise SceneError(f"{path}: snapshot attribute {name!r} = {v!r}: expected a finite number")
    return x


def _json(path: Path, f, name: str, default, kind: type):
    v = attribute(f, name, "snapshot", default)
    try:
        x = json.loads(v)
    except (TypeError, ValueError):
        x = None
    if not isinstance(x, kind):
        raise SceneError(f"{path}: snapshot attribute {name!r} = {v!r}: expected a JSON {kind.__name__}")
    return x


def _check_names(path: Path, materials: list, soil: list, probes: dict) -> None:
    """Soil materials among the materials; each probe a {kind, point, ...} object."""
    unknown = [m for m in soil if m not in materials]
    if unknown:
        raise SceneError(f"{path}: snapshot attribute 'soil_materials' names {unknown}, not among the "
                         f"materials {materials}")
    for name, probe in probes.items():
        if not (isinstance(probe, dict) and isinstance(probe.get("kind"), str)
                and isinstance(probe.get("point"), list)):
            raise SceneError(f"{path}: snapshot attribute 'probes': {name!r} = {probe!r}: expected an object "
                             "with kind and point")


def _check_shapes(path: Path, data: dict, dim: int) -> None:
    """position and velocity (n, dim), the other datasets a report reads n values."""
    n = data["position"].shape[0] if data["position"].ndim else -1
    for k in (*SNAPSHOT_DATASETS, "mass", "density"):
        v = data.get(k)
        want = (n, dim) if k in ("position", "velocity") else (n,)
        if v is not None and v.shape != want:
            raise SceneError(f"{path}: snapshot dataset {k!r} has shape {v.shape}, expected {want}")


def snapshot_files(folder: Path) -> list[Path]:
    return sorted((Path(folder) / "snapshots").glob("snap_*.h5"))


def soil_mask(s: Snapshot) -> np.ndarray:
    soil = [s.materials.index(m) for m in s.soil]
    return (s.data["wall_group"] < 0) & np.isin(s.data["material"], soil)


def bed_levels(s: Snapshot, points: np.ndarray, select: np.ndarray | None = None) -> np.ndarray:
    """Bed level above horizontal points (m, dim - 1) of one snapshot: of its soil materials, or
    of the particles `select` picks."""
    d = s.data
    for k in ("mass", "density"):
        if k not in d:
            raise SceneError(f"{s.path}: snapshot lacks dataset {k!r} (the bed level needs it: snapshots "
                             "since kolk 0.1's bed analysis hold it)")
    return level_points(d["position"], d["mass"] / d["density"], soil_mask(s) if select is None else select,
                        points, s.dim, s.h,
                        normalisation(s.dim, s.h), LEVEL_STEP * s.dx, on_floor=True)


def bed_points(s: Snapshot, spacing: float | None = None) -> tuple[list[np.ndarray], np.ndarray]:
    """Axes ([x] or [x, y]) over the soil's horizontal extent in snapshot s, and the points."""
    mask = soil_mask(s)
    xy = s.data["position"][mask, : s.dim - 1]
    step = spacing or (SPACING_2D if s.dim == 2 else SPACING_3D) * s.dx
    axes = [np.arange(xy[:, a].min(), xy[:, a].max() + 0.5 * step, step) for a in range(s.dim - 1)]
    grid = np.meshgrid(*axes, indexing="xy")  # 3D: (ny, nx)
    return axes, np.stack([g.ravel() for g in grid], axis=1)


@dataclass
class BedSeries:
    times: np.ndarray  # (k,)
    axes: list  # [x] or [x, y]
    level: np.ndarray  # (k, nx) or (k, ny, nx); nan where no soil; the floor's top where at_floor
    files: list  # [bed.h5, csv...]
    at_floor: np.ndarray  # like level: where the bed is the floor's (sph_core.levels.at_floor)
    floor: float  # the floor's top [m] (floor_level of the soil at the first snapshot)
    dx: float  # particle spacing [m]

    @property
    def scour(self) -> np.ndarray:
        """Initial level minus level: positive where eroded."""
        return self.level[0] - self.level


def bed_series(folder: Path, times: list[float] | None = None, spacing: float | None = None) -> BedSeries | None:
    """Bed levels at every snapshot in folder/snapshots (or those nearest to `times`, always with
    the first); None when the run has no soil. Where a point had a bed at the first snapshot and
    the level is nan later (eroded down to the floor), the floor's top, marked at_floor. Writes
    folder/bed/bed.h5 and bed_t<time>.csv."""
    files = snapshot_files(folder)
    if not files:
        return None
    first = read_snapshot(files[0])
    if not first.soil or not soil_mask(first).any():
        return None
    if times:
        stamps = np.array([_time_of(f) for f in files])
        picked = {0} | {int(np.argmin(np.abs(stamps - t))) for t in times}
        files = [files[i] for i in sorted(picked)]
    axes, points = bed_points(first)
    shape = tuple(a.size for a in reversed(axes))  # (nx,) or (ny, nx)
    ts, levels = [], []
    for f in files:
        s = read_snapshot(f)
        ts.append(s.time)
        levels.append(bed_levels(s, points).reshape(shape))
    level = np.array(levels)
    floor = floor_level(first.data["position"], soil_mask(first), first.dim, first.dx)
    floored = at_floor(level, level[0], floor)  # as the monitors read it
    level[floored] = floor
    series = BedSeries(np.array(ts), axes, level, [], floored, floor, first.dx)
    series.files = _save(Path(folder) / "bed", series, first)
    return series


def _time_of(path: Path) -> float:
    with open_h5(path, "snapshot") as f:
        return _number(path, f, "time")


def _save(folder: Path, b: BedSeries, s: Snapshot) -> list[Path]:
    names = ["x", "y"][: len(b.axes)]
    data = {"time": b.times, **dict(zip(names, b.axes)), "level": b.level, "scour": b.scour,
            "at_floor": b.at_floor.astype(np.uint8)}
    write_h5(folder / "bed.h5", data, {"dx": s.dx, "dim": s.dim, "method": METHOD, "floor_m": b.floor,
                                       "soil_materials": json.dumps(s.soil)})
    files = [folder / "bed.h5"]
    grid = np.meshgrid(*b.axes, indexing="xy")
    for t, level, scour in zip(b.times, b.level, b.scour):
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow([*names, "level_m", "scour_m"])
        for row in zip(*(g.ravel() for g in grid), level.ravel(), scour.ravel()):
            w.writerow([f"{v:.6g}" for v in row])
        path = folder / f"bed_t{t:09.3f}.csv"
        atomic_write_text(path, buf.getvalue())
        files.append(path)
    return files
