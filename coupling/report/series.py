"""The time series a run wrote (RUN/timeseries.h5): every dataset but "time" is a signal, one
panel each (a vector signal, one line per component) in RUN/report.png, and start, end, min and
max of each in the summary."""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np

from coupling.report.plotting import pyplot, save_figure
from sph_core.h5read import attribute, numbers, open_h5
from sph_core.schema import SceneError

MAX_PANELS = 16  # signals plotted; the summary has them all


def read_run(folder: Path) -> tuple[dict, dict]:
    """({name: array}, {name: unit}) of folder/timeseries.h5: a 1-D "time" and signals sampled at
    each time; anything else is a one-line SceneError naming the file."""
    path = Path(folder) / "timeseries.h5"
    if not path.is_file():
        raise SceneError(f"{path}: no such file (give the output folder of `kolk run`)")
    with open_h5(path, "time series") as f:
        data = {k: numbers(f, k, "time series") for k in f}
        units = _units(path, attribute(f, "units", "time series", "{}"))
    if "time" not in data:
        raise SceneError(f"{path}: no 'time' dataset")
    n = data["time"].shape
    if len(n) != 1:
        raise SceneError(f"{path}: dataset 'time' has shape {n}, expected (samples,)")
    for k, v in data.items():
        if v.shape[:1] != n:
            raise SceneError(f"{path}: dataset {k!r} has shape {v.shape}: expected {n[0]} samples, one per time")
    return data, units


def _units(path: Path, text) -> dict:
    try:
        units = json.loads(text)
    except (TypeError, ValueError):
        units = None
    if not isinstance(units, dict) or not all(isinstance(u, str) for u in units.values()):
        raise SceneError(f"{path}: attribute 'units' = {text!r}: expected a JSON object of unit names")
    return units


def summary(data: dict, units: dict) -> dict:
    """start, end, min and max (nan-aware: a dry gauge reads nan) of each signal."""
    out = {}
    for name, v in data.items():
        if name == "time" or v.size == 0:
            continue
        v2 = v.reshape(v.shape[0], -1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-nan columns give nan
            lo, hi = np.nanmin(v2, axis=0), np.nanmax(v2, axis=0)
        out[name] = {"unit": units.get(name, ""), "start": v2[0].tolist(), "end": v2[-1].tolist(),
                     "min": lo.tolist(), "max": hi.tolist()}
    return out


def series_figure(path: Path, data: dict, stats: dict) -> Path:
    """One panel per signal (the first MAX_PANELS) against time."""
    plt = pyplot()
    names = list(stats)[:MAX_PANELS]
    t = data["time"]
    fig, axes = plt.subplots(max(1, len(names)), 1, figsize=(8, 1.9 * max(1, len(names)) + 0.5), sharex=True,
                             squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        ax.plot(t, data[name].reshape(t.size, -1), lw=1)
        ax.set_ylabel(f"[{stats[name]['unit']}]" if stats[name]["unit"] else "")
        ax.set_title(name, fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    return save_figure(fig, path)


def describe_series(r: dict) -> str:
    lines = [f"{r['run']}: {r['samples']} samples to t = {r['t_end']:.4g} s"]
    for name, s in r["signals"].items():
        fmt = lambda xs: ", ".join(f"{x:.4g}" for x in xs)  # noqa: E731
        unit = f" [{s['unit']}]" if s["unit"] else ""
        lines.append(f"  {name}{unit}: start {fmt(s['start'])}, end {fmt(s['end'])}, "
                     f"min {fmt(s['min'])}, max {fmt(s['max'])}")
    lines.append(f"figure: {r['figure']}")
    return "\n".join(lines)
