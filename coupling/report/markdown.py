"""RUN/report.md: the key figures of a report (cost, scour at the probes, marked where eroded to
the floor, the deepest scour on the final bed and where) and its pictures, as markdown."""
from __future__ import annotations

import math
import os
from pathlib import Path

from sph_core.atomic import atomic_write_text


def _f(x, unit: str = "", digits: int = 4) -> str:
    """x to `digits` figures with its unit; n/a for None or nan, a non-number as it is."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return str(x)
    return f"{x:.{digits}g}{unit}"


def floor_notes(probe: dict) -> tuple[str, str]:
    """(after the max, after the final value) of a scour probe: " (eroded to the floor)" after the
    final value where it is at the floor, else after the max where that reached it."""
    note = " (eroded to the floor)"
    if probe.get("final_at_floor"):
        return "", note
    return (note if probe.get("reached_floor") else ""), ""


def _megabytes(n):
    return n / 1e6 if isinstance(n, (int, float)) and not isinstance(n, bool) else n


def _cost(c: dict) -> list[str]:
    rows = [("scene", c.get("source") or c.get("scene")), ("status", c.get("status")),
            ("simulated time", _f(c.get("sim_time"), " s")), ("wall time", _f(c.get("wall_s"), " s")),
            ("particles", c.get("particles")), ("steps", c.get("steps")), ("macro steps", c.get("macro_steps")),
            ("particle-steps/s", _f(c.get("particle_steps_per_s"), "", 3)),
            ("peak memory", _f(_megabytes(c["peak_rss_bytes"]), " MB") if "peak_rss_bytes" in c else None),
            ("particles removed (left the domain)", c.get("particles_removed"))]
    return ["| run | |", "|---|---|", *(f"| {k} | {v} |" for k, v in rows if v is not None)]


def write_markdown(path: Path, r: dict) -> Path:
    lines = [f"# Report: {r['run']}", ""]
    if "cost" in r:
        lines += _cost(r["cost"]) + [""]
    for c in r["components"]:
        rel = lambda f: os.path.relpath(f, path.parent)  # noqa: E731
        lines += [f"## {rel(c['folder']) if c['folder'] != str(path.parent) else 'particles'}"
                  f" ({c['snapshots']} snapshots)", ""]
        probes = c.get("scour_probes", {})
        if probes:
            lines += ["| scour probe | at [m] | max scour [m] | when [s] | final [m] |", "|---|---|---|---|---|"]
            notes = {n: floor_notes(p) for n, p in probes.items()}
            lines += [f"| {n} | {', '.join(f'{x:g}' for x in p['point'])} | {_f(p['max_m'])}{notes[n][0]} | "
                      f"{_f(p['t_max_s'])} | {_f(p['final_m'])}{notes[n][1]} |" for n, p in probes.items()]
            lines.append("")
        bed = c.get("bed", {})
        if "final_max_scour" in bed:
            s, d, m = bed["final_max_scour"], bed["final_max_deposit"], bed["max_scour_over_time"]
            at = lambda xs: ", ".join(f"{x:.3g}" for x in xs)  # noqa: E731
            lines += [f"Final bed (t = {bed['times_s'][-1]:.4g} s, {bed['points']} points): deepest scour "
                      f"{_f(s['m'])} m at ({at(s['at'])}) m, highest deposit {_f(d['m'])} m at ({at(d['at'])}) m; "
                      f"deepest scour over the snapshots {_f(m['m'])} m at t = {_f(m['t_s'])} s. "
                      f"Bed data: {', '.join(rel(f) for f in bed['files'][:2])}"
                      f"{' ...' if len(bed['files']) > 2 else ''}.", ""]
        lines += [f"![{Path(f).stem}]({rel(f)})" for f in c["figures"]] + [""]
        if "paraview" in c:
            lines += [f"ParaView: open {rel(c['paraview'])}.", ""]
    lines += [f"![time series]({os.path.relpath(r['figure'], path.parent)})", ""]
    atomic_write_text(path, "\n".join(lines))
    return path
