"""`kolk report RUN`: what a run wrote, plotted and summed up, for a plain or a coupled run.

RUN/report.png: every time-series signal (RUN/timeseries.h5). For each folder with particle
snapshots (RUN, or RUN/<component> of a coupled run), in that folder: bed/bed.h5 and CSVs (bed
profile or topography at each snapshot, coupling.report.bed), scour_probes.png, bed_profiles.png,
bed_map.png (runs with soil), phases_initial.png, phases_final.png, velocity_final.png (pyvista
renders), optionally ParaView files (vtk/*.vtp, particles.pvd); RUN/report.md sums it all up."""
from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from coupling.report import figures, render
from coupling.report.bed import bed_series, read_snapshot, snapshot_files
from coupling.report.markdown import write_markdown
from coupling.report.series import describe_series, read_run, series_figure, summary
from sph_core.schema import SceneError


def snapshot_folders(folder: Path) -> list[Path]:
    """RUN itself and/or its component folders that hold snapshots/."""
    folder = Path(folder)
    out = [folder] if snapshot_files(folder) else []
    return out + sorted(d for d in folder.iterdir() if d.is_dir() and snapshot_files(d))


def scour_signals(data: dict, probes: dict) -> dict[str, np.ndarray]:
    """Time-series signals of the scour probes: a dataset named like the probe, or
    <component>.<probe> in a coupled run."""
    out = {}
    for name, p in probes.items():
        if p["kind"] != "scour":
            continue
        for key in data:
            if key == name or key.endswith("." + name):
                out[name] = data[key]
    return out


def _peak(t: np.ndarray, v: np.ndarray) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if not np.isfinite(v).any():
            return {"max_m": math.nan, "t_max_s": math.nan, "final_m": math.nan}
        k = int(np.nanargmax(v))
        return {"max_m": float(v[k]), "t_max_s": float(t[k]), "final_m": float(v[-1])}


def _bed_summary(b) -> dict:
    """Largest scour and deposit on the final bed, and where; largest scour over all snapshots."""
    final = b.scour[-1]
    grid = np.meshgrid(*b.axes, indexing="xy")
    out = {"times_s": b.times.tolist(), "points": int(final.size), "files": [str(f) for f in b.files]}
    if np.isfinite(final).any():
        k, j = int(np.nanargmax(final)), int(np.nanargmin(final))
        out["final_max_scour"] = {"m": float(final.flat[k]), "at": [float(g.flat[k]) for g in grid]}
        out["final_max_deposit"] = {"m": float(-final.flat[j]), "at": [float(g.flat[j]) for g in grid]}
        peaks = np.nanmax(b.scour.reshape(len(b.times), -1), axis=1)
        out["max_scour_over_time"] = {"m": float(np.nanmax(peaks)), "t_s": float(b.times[int(np.nanargmax(peaks))])}
    return out


def _snapshot_outputs(folder: Path, data: dict, times, vtk: bool) -> dict:
    files = snapshot_files(folder)
    first, last = read_snapshot(files[0]), read_snapshot(files[-1])
    out = {"folder": str(folder), "snapshots": len(files), "figures": []}
    probes = scour_signals(data, first.probes) if data else {}
    if probes:
        out["scour_probes"] = {name: {**_peak(data["time"], v), "point": first.probes[name]["point"]}
                               for name, v in probes.items()}
        out["figures"].append(figures.scour_probes(folder / "scour_probes.png", data["time"], probes,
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
    times: bed profiles at the snapshots nearest to these times (default: every snapshot)."""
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


def _run_summary(path: Path) -> dict:
    """RUN/run.json, the summary `kolk run` wrote; junk there is a one-line SceneError."""
    try:
        summary = json.loads(path.read_bytes())
    except (OSError, ValueError) as e:
        raise SceneError(f"{path}: not a readable run summary (JSON): {e}") from None
    if not isinstance(summary, dict):
        raise SceneError(f"{path}: not a run summary: expected a JSON object, got {type(summary).__name__}")
    return summary


def describe(r: dict) -> str:
    lines = [describe_series(r)]
    for c in r["components"]:
        for name, p in c.get("scour_probes", {}).items():
            lines.append(f"scour at {name} {p['point']}: max {p['max_m']:.4g} m at t = {p['t_max_s']:.4g} s, "
                         f"final {p['final_m']:.4g} m")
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
