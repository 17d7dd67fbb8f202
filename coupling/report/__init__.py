"""`kolk report RUN`: what a run wrote, plotted and summed up, for a plain or a coupled run.

RUN/report.png: every time-series signal (RUN/timeseries.h5). For each folder with particle
snapshots (RUN, or RUN/<component> of a coupled run), in that folder: bed/bed.h5 and CSVs (bed
profile or topography at each snapshot, coupling.report.bed), scour_probes.png, bed_profiles.png,
bed_map.png (runs with soil), phases_initial.png, phases_final.png, velocity_final.png (pyvista
renders), optionally ParaView files (vtk/*.vtp, particles.pvd); RUN/report.md sums it all up."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from coupling.report import figures, render
from coupling.report.bed import Snapshot, bed_levels, bed_series, read_snapshot, snapshot_files
from coupling.report.markdown import floor_notes, write_markdown
from coupling.report.series import describe_series, read_run, series_figure, summary
from sph_core.levels import floor_level
from sph_core.schema import SceneError


def snapshot_folders(folder: Path) -> list[Path]:
    """RUN itself and/or its component folders that hold snapshots/."""
    folder = Path(folder)
    out = [folder] if snapshot_files(folder) else []
    return out + sorted(d for d in folder.iterdir() if d.is_dir() and snapshot_files(d))


def scour_signals(data: dict, probes: dict, kind: str = "scour") -> dict[str, np.ndarray]:
    """Time-series signals of the probes of this kind (scour, or surface: wave gauges): a dataset
    named like the probe, or <component>.<probe> in a coupled run."""
    out = {}
    for name, p in probes.items():
        if p["kind"] != kind:
            continue
        for key in data:
            if key == name or key.endswith("." + name):
                out[name] = data[key]
    return out


FLOOR_TOLERANCE = 0.25  # a scour within this many spacings of the depth to the floor reached it


def floor_depths(s: Snapshot, probes: dict) -> dict[str, float]:
    """Depth to the fixed floor at each probe in snapshot s (the run's first), as the scour
    monitor reads it there (sph_core.monitors): the bed level of the probe's material at its point
    (sph_core.levels, as the monitor's level at the start) minus the floor's top (floor_level:
    half a spacing below the material's lowest mobile particle); nan where there is no such bed or
    the snapshot lacks mass and density."""
    d = s.data
    out = {}
    for name, p in probes.items():
        out[name] = math.nan
        if p.get("material") not in s.materials or "mass" not in d or "density" not in d:
            continue
        select = (d["wall_group"] < 0) & (d["material"] == s.materials.index(p["material"]))
        bed0 = bed_levels(s, p["point"], select)[0]
        out[name] = float(bed0 - floor_level(d["position"], select, s.dim, s.dx))
    return out


def to_floor(v: np.ndarray, floor: float) -> tuple[np.ndarray, np.ndarray]:
    """(a scour series, where it was nan after finite values). Runs written before the monitors
    read the floor have nan where the bed was eroded down to it: there the series becomes
    `floor`, the depth to the floor, or where that is unknown (nan) the last finite value; and a
    scour deeper than the floor (read below it, as monitors did before they stopped at the
    floor) is the depth to the floor."""
    v = np.array(v, dtype=np.float64)
    finite = np.isfinite(v)
    gone = ~finite & (np.cumsum(finite) > 0)
    if math.isfinite(floor):
        np.minimum(v, floor, out=v, where=finite)
    if gone.any():
        if math.isfinite(floor):
            v[gone] = floor
        else:
            v = v[np.maximum.accumulate(np.where(finite, np.arange(v.size), 0))]
    return v, gone


def _peak(t: np.ndarray, v: np.ndarray, floor: float = math.nan, dx: float = math.nan) -> dict:
    """Largest scour of a probe's series (and when), its final value, the depth to the floor
    there (floor_m) and whether the scour reached it within FLOOR_TOLERANCE dx (reached_floor: at
    any time, first at t_floor_s; final_at_floor: at the end); a nan after finite values is the
    floor reached (to_floor)."""
    v, gone = to_floor(v, floor)
    out = {"max_m": math.nan, "t_max_s": math.nan, "final_m": math.nan, "floor_m": floor,
           "reached_floor": False, "final_at_floor": False, "t_floor_s": math.nan}
    if not np.isfinite(v).any():
        return out
    k = int(np.nanargmax(v))
    reached = gone | (v >= floor - FLOOR_TOLERANCE * dx)  # all False where floor or dx is nan
    out.update(max_m=float(v[k]), t_max_s=float(t[k]), final_m=float(v[-1]),
               reached_floor=bool(reached.any()), final_at_floor=bool(reached[-1]),
               t_floor_s=float(t[int(np.argmax(reached))]) if reached.any() else math.nan)
    return out


def _bed_summary(b) -> dict:
    """Largest scour and deposit on the final bed, and where; largest scour over all snapshots.
    A scour where the bed was eroded down to the floor (bed_series: at_floor) is the depth to the
    floor; reached_floor where the deepest point is at the floor (at_floor, or within
    FLOOR_TOLERANCE dx of it), with the depth to the floor there (floor_m)."""
    final = b.scour[-1]
    grid = np.meshgrid(*b.axes, indexing="xy")
    out = {"times_s": b.times.tolist(), "points": int(final.size), "files": [str(f) for f in b.files]}
    if np.isfinite(final).any():
        depth = b.level[0] - b.floor  # depth to the floor at each point (nan where unknown)
        reached = (b.at_floor | (b.scour >= depth - FLOOR_TOLERANCE * b.dx)).reshape(len(b.times), -1)
        k, j = int(np.nanargmax(final)), int(np.nanargmin(final))
        out["final_max_scour"] = {"m": float(final.flat[k]), "at": [float(g.flat[k]) for g in grid],
                                  "reached_floor": bool(reached[-1, k]), "floor_m": float(depth.flat[k])}
        out["final_max_deposit"] = {"m": float(-final.flat[j]), "at": [float(g.flat[j]) for g in grid]}
        scour = b.scour.reshape(len(b.times), -1)
        peaks = np.nanmax(scour, axis=1)
        kt = int(np.nanargmax(peaks))
        kp = int(np.nanargmax(scour[kt]))
        out["max_scour_over_time"] = {"m": float(peaks[kt]), "t_s": float(b.times[kt]),
                                      "reached_floor": bool(reached[kt, kp])}
    return out


def _snapshot_outputs(folder: Path, data: dict, times, vtk: bool) -> dict:
    files = snapshot_files(folder)
    first, last = read_snapshot(files[0]), read_snapshot(files[-1])
    out = {"folder": str(folder), "snapshots": len(files), "figures": []}
    probes = scour_signals(data, first.probes) if data else {}
    if probes:
        floor = floor_depths(first, {n: first.probes[n] for n in probes})
        out["scour_probes"] = {name: {**_peak(data["time"], v, floor[name], first.dx),
                                      "point": first.probes[name]["point"]} for name, v in probes.items()}
        series = {name: to_floor(v, floor[name])[0] for name, v in probes.items()}
        out["figures"].append(figures.scour_probes(folder / "scour_probes.png", data["time"], series,
                                                   {n: first.probes[n]["point"] for n in probes}))
    b = bed_series(folder, times)
    if b is not None:
        out["bed"] = _bed_summary(b)
        out["figures"] += [figures.bed_profiles(folder / "bed_profiles.png", b),
                           figures.bed_map(folder / "bed_map.png", b)]
    out["figures"] += [render.phases(folder / "phases_initial.png", first),
                       render.phases(folder / "phases_final.png", last),
                       render.velocity(folder / "velocity_final.png", last)]
    if vtk:
        from sph_core.vtk import snapshots_to_vtk

        out["paraview"] = str(snapshots_to_vtk(folder))
    out["figures"] = [str(f) for f in out["figures"]]
    return out


def report(folder: Path, times: list[float] | None = None, vtk: bool = False) -> dict:
    """Everything above for the run folder; returns the figures as a dict (the --json object).
    times: bed profiles at the snapshots nearest to these times (default: every snapshot).
    A sweep's folder (SWEEP/sweep.json): coupling.report.sweep."""
    from coupling.report.sweep import is_sweep, sweep_report

    if is_sweep(folder):
        return sweep_report(folder, times=times, vtk=vtk)
    folder = Path(folder)
    data, units = read_run(folder)
    stats = summary(data, units)
    result = {"run": str(folder), "samples": int(data["time"].size),
              "t_end": float(data["time"][-1]) if data["time"].size else 0.0, "signals": stats,
              "figure": str(series_figure(folder / "report.png", data, stats))}
    run_json = folder / "run.json"
    if run_json.is_file():
        result["cost"] = _run_summary(run_json)
    result["components"] = [_snapshot_outputs(f, data, times, vtk) for f in snapshot_folders(folder)]
    result["summary"] = str(write_markdown(folder / "report.md", result))
    return result


def json_object(path: Path, what: str) -> dict:
    """A JSON object kolk wrote (`what`: a run summary, a sweep file); junk there is a one-line SceneError."""
    try:
        obj = json.loads(path.read_bytes())
    except (OSError, ValueError) as e:
        raise SceneError(f"{path}: not a readable {what} (JSON): {' '.join(str(e).split())}") from None
    if not isinstance(obj, dict):
        raise SceneError(f"{path}: not a {what}: expected a JSON object, got {type(obj).__name__}")
    return obj


def _run_summary(path: Path) -> dict:
    """RUN/run.json, the summary `kolk run` wrote."""
    return json_object(path, "run summary")


def describe(r: dict) -> str:
    if "sweep" in r:
        from coupling.report.sweep import describe_sweep

        return describe_sweep(r)
    lines = [describe_series(r)]
    for c in r["components"]:
        for name, p in c.get("scour_probes", {}).items():
            at_max, at_end = floor_notes(p)
            lines.append(f"scour at {name} {p['point']}: max {p['max_m']:.4g} m{at_max} at t = {p['t_max_s']:.4g} s, "
                         f"final {p['final_m']:.4g} m{at_end}")
        bed = c.get("bed", {})
        if "final_max_scour" in bed:
            s, d = bed["final_max_scour"], bed["final_max_deposit"]
            lines.append(f"final bed ({c['folder']}): deepest scour {s['m']:.4g} m at {s['at']}, "
                         f"highest deposit {d['m']:.4g} m at {d['at']}")
        lines += [f"figure: {f}" for f in c["figures"]]
        if "paraview" in c:
            lines.append(f"ParaView: {c['paraview']}")
    lines.append(f"summary: {r['summary']}")
    return "\n".join(lines)
