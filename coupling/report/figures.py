"""Report figures (matplotlib, Agg): scour at the probes against time (seed fig. 12 left), bed
profiles initial against later (fig. 16), and the bed map: scour over (x, y) at the end in 3D
(fig. 12 right), over (x, t) in 2D. Each written atomically as a PNG."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from coupling.report.bed import BedSeries
from coupling.report.plotting import pyplot, save_figure

def scour_probes(path: Path, t: np.ndarray, probes: dict[str, np.ndarray], points: dict[str, list]) -> Path:
    """Scour depth [m] against time, one line per probe (name: series)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, v in probes.items():
        where = ", ".join(f"{c:g}" for c in points.get(name, []))
        ax.plot(t, v, lw=1.2, label=f"{name} ({where} m)" if where else name)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("scour depth [m] (+ eroded)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


def _profile(b: BedSeries) -> tuple[np.ndarray, np.ndarray]:
    """(x, level (k, nx)) along x: the profile in 2D, the centre line in y in 3D."""
    if len(b.axes) == 1:
        return b.axes[0], b.level
    return b.axes[0], b.level[:, b.axes[1].size // 2, :]


def bed_profiles(path: Path, b: BedSeries) -> Path:
    plt = pyplot()
    x, level = _profile(b)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True, height_ratios=(2, 1))
    for k in range(1, len(b.times) - 1):
        top.plot(x, level[k], color="0.75", lw=0.8)
    top.plot(x, level[0], color="k", lw=1.3, label=f"initial, t = {b.times[0]:.3g} s")
    top.plot(x, level[-1], color="C3", lw=1.3, label=f"final, t = {b.times[-1]:.3g} s")
    top.set_ylabel("bed level [m]")
    where = "" if len(b.axes) == 1 else f" along y = {b.axes[1][b.axes[1].size // 2]:.3g} m"
    top.set_title(f"bed profile{where} (grey: snapshots between)", fontsize=9)
    top.legend(fontsize=8)
    bottom.plot(x, level[0] - level[-1], color="C3", lw=1.0)
    scour_axes(bottom, top)
    fig.tight_layout()
    return save_figure(fig, path)


def scour_axes(bottom, top) -> None:
    """The scour panel's zero line and labels under a bed-level panel; both gridded."""
    bottom.axhline(0.0, color="0.6", lw=0.8)
    bottom.set_ylabel("scour [m]")
    bottom.set_xlabel("x [m]")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)


def bed_map(path: Path, b: BedSeries) -> Path:
    plt = pyplot()
    scour = b.scour
    lim = np.nanmax(np.abs(scour)) or 1.0
    fig, ax = plt.subplots(figsize=(9, 4.5))
    if len(b.axes) == 2:
        m = ax.pcolormesh(b.axes[0], b.axes[1], scour[-1], cmap="RdBu_r", vmin=-lim, vmax=lim, shading="nearest")
        ax.contour(b.axes[0], b.axes[1], b.level[-1], colors="k", linewidths=0.5, levels=10)
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
        ax.set_title(f"scour at t = {b.times[-1]:.3g} s (contours: bed level)", fontsize=9)
    else:
        m = ax.pcolormesh(b.axes[0], b.times, scour, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="nearest")
        ax.set_ylabel("t [s]")
        ax.set_title("scour along the bed over time", fontsize=9)
    fig.colorbar(m, ax=ax, label="scour [m] (+ eroded, - deposited)")
    ax.set_xlabel("x [m]")
    fig.tight_layout()
    return save_figure(fig, path)
