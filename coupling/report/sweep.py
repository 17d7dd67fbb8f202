"""`kolk report SWEEP`: the variants of a `kolk sweep` (SWEEP/sweep.json, one run folder per
variant) side by side. For each finished variant: its cost (run.json), max, time of the max and
final scour at every scour probe (as `kolk report` of the variant gives them), deepest scour and
highest deposit on the final bed, and the wave height at every surface monitor (max - min of the
level over the second half of the record). Variants with the same values are an ensemble: each
result as mean, standard deviation (n - 1), min and max over its finished members. Writes
SWEEP/sweep_results.csv, SWEEP/sweep_report.md and matplotlib figures SWEEP/sweep_*.png."""
from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import warnings
from pathlib import Path

import numpy as np

from coupling.report import (_bed_summary, _peak, _run_summary, floor_depths, json_object, scour_signals,
                             snapshot_folders, to_floor)
from coupling.report.bed import bed_series, read_snapshot, snapshot_files
from coupling.report.figures import _profile, scour_axes
from coupling.report.markdown import _f
from coupling.report.plotting import pyplot, save_figure
from coupling.report.series import read_run
from coupling.sweep.runner import KIND, SWEEP_FILE, VERSION
from sph_core.atomic import atomic_write_text
from sph_core.schema import SceneError, UsageError

COST = ("particles", "steps", "macro_steps", "wall_s")  # from each variant's run.json
STATS = ("mean", "std", "min", "max")
PEAK = ("max_m", "t_max_s", "final_m", "reached_floor", "t_floor_s")  # of a scour probe, from _peak


def is_sweep(folder: Path) -> bool:
    return (Path(folder) / SWEEP_FILE).is_file()


def read_sweep(folder: Path) -> dict:
    """SWEEP/sweep.json, checked; junk or a missing key is a one-line SceneError naming both."""
    path = Path(folder) / SWEEP_FILE
    s = json_object(path, "sweep file")
    if s.get("kind") != KIND:
        raise SceneError(f"{path}: 'kind' = {s.get('kind')!r}: expected {KIND!r} (a file `kolk sweep` wrote)")
    if s.get("version") != VERSION:
        raise SceneError(f"{path}: 'version' = {s.get('version')!r}: expected {VERSION}")
    keys = _field(path, s, "keys", list, "keys")
    if not all(isinstance(k, str) for k in keys):
        raise SceneError(f"{path}: 'keys' = {keys!r}: expected a list of names")
    ensemble = s.get("ensemble", 1)
    if not (isinstance(ensemble, int) and not isinstance(ensemble, bool) and ensemble >= 1):
        raise SceneError(f"{path}: 'ensemble' = {ensemble!r}: expected a whole number >= 1")
    variants = []
    for i, v in enumerate(_field(path, s, "variants", list, "variants")):
        where = f"variants[{i}]"
        if not isinstance(v, dict):
            raise SceneError(f"{path}: {where} = {v!r}: expected an object")
        folder_, status = (_field(path, v, k, str, f"{where}.{k}") for k in ("folder", "status"))
        values = _field(path, v, "values", dict, f"{where}.values")
        missing = [k for k in keys if k not in values]
        if missing:
            raise SceneError(f"{path}: {where}.values lacks {missing[0]!r}, one of the swept keys {keys}")
        member = v.get("member", 0)
        if not (isinstance(member, int) and not isinstance(member, bool) and member >= 0):
            raise SceneError(f"{path}: {where}.member = {member!r}: expected a whole number >= 0")
        variants.append({"name": v["name"] if isinstance(v.get("name"), str) else folder_,
                         "folder": folder_, "values": {k: values[k] for k in keys}, "member": member,
                         "status": status})
    scene = s["scene"] if isinstance(s.get("scene"), str) else None
    return {"scene": scene, "keys": keys, "ensemble": ensemble, "variants": variants}


def _field(path: Path, obj: dict, key: str, kind: type, where: str):
    if key not in obj:
        raise SceneError(f"{path}: no {where!r} (a sweep file of `kolk sweep` holds kind, version, keys, variants; "
                         "each variant name, folder, values, member, status)")
    if not isinstance(obj[key], kind):
        raise SceneError(f"{path}: {where!r} = {obj[key]!r}: expected a JSON {kind.__name__}")
    return obj[key]


def wave_height(t: np.ndarray, level: np.ndarray) -> float:
    """max - min of a surface level over the second half of the record (nan where it is dry throughout)."""
    late = level[t >= t[0] + 0.5 * (t[-1] - t[0])] if t.size else level
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(np.nanmax(late) - np.nanmin(late)) if np.isfinite(late).any() else math.nan


def _variant(folder: Path) -> tuple[dict, dict, dict]:
    """(cost, results, curves) of one finished variant's run folder; curves: the scour series and
    final bed profiles, for the overlaid figures. reached_floor as 0 or 1."""
    data, _ = read_run(folder)
    run_json = folder / "run.json"
    summary = _run_summary(run_json) if run_json.is_file() else {}
    cost = {k: summary[k] for k in COST if k in summary}
    results, curves = {}, {"scour": {}, "bed": {}}
    folders = snapshot_folders(folder)
    t = data["time"]
    for f in folders:
        prefix = "" if len(folders) == 1 else f"{f.name}."
        first = read_snapshot(snapshot_files(f)[0])
        probes = first.probes
        scour = scour_signals(data, probes)
        floor = floor_depths(first, {n: probes[n] for n in scour})
        for name, v in scour.items():  # as _snapshot_outputs reads them
            peak = _peak(t, v, floor[name], first.dx)
            results.update({f"{prefix}{name}.{k}": float(peak[k]) for k in PEAK})
            curves["scour"][prefix + name] = (t, to_floor(v, floor[name])[0])
        b = bed_series(f)
        if b is not None:
            bed = _bed_summary(b)
            for what, word in (("final_max_scour", "deepest_scour"), ("final_max_deposit", "highest_deposit")):
                if what in bed:
                    results[f"{prefix}bed.{word}_m"] = bed[what]["m"]
                    results.update({f"{prefix}bed.{word}_{axis}_m": x for axis, x in zip("xy", bed[what]["at"])})
            curves["bed"][f.name if prefix else ""] = (b, *_profile(b))
        for name, v in scour_signals(data, probes, kind="surface").items():
            results[f"{prefix}{name}.wave_height_m"] = wave_height(t, v)
    return cost, results, curves


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _headline(name: str) -> bool:
    """A result the figures and the printed table show: max scour, when a probe reached the floor,
    deepest scour, highest deposit, wave height."""
    return name.endswith((".max_m", ".t_floor_s", "bed.deepest_scour_m", "bed.highest_deposit_m", ".wave_height_m"))


def _shown_status(v: dict) -> str:
    return f"unreadable: {v['error']}" if "error" in v else v["status"]


def _group(members: list[dict], names: list[str]) -> dict:
    """Mean, standard deviation (n - 1; nan for one member), min and max of each result over the
    finished members of one group, and their mean cost."""
    done = [v for v in members if "results" in v]
    bad = [v for v in members if "results" not in v]
    if not bad:
        status = "finished"
    elif len(members) == 1:
        status = _shown_status(bad[0])
    else:
        status = f"{len(done)} of {len(members)} finished; " + "; ".join(
            f"member {v['member']}: {_shown_status(v)}" for v in bad)
    out = {"values": members[0]["values"], "members": [v["member"] for v in members], "n": len(done),
           "status": status, "cost": {}, "results": {}}
    if not done:
        return out
    for k in COST:
        xs = [v["cost"][k] for v in done if _number(v["cost"].get(k))]
        if len(xs) == len(done):
            out["cost"][k] = float(np.mean(xs))
    for name in names:
        xs = np.array([v["results"].get(name, math.nan) for v in done], dtype=float)
        out["results"][name] = {"mean": float(np.mean(xs)),
                                "std": float(np.std(xs, ddof=1)) if xs.size > 1 else math.nan,
                                "min": float(np.min(xs)), "max": float(np.max(xs)), "n": int(xs.size)}
    return out


def sweep_report(folder: Path, times: list[float] | None = None, vtk: bool = False) -> dict:
    """The sweep's table (sweep_results.csv, sweep_report.md) and figures; returns them as a dict
    (the --json object)."""
    folder = Path(folder)
    if times or vtk:
        raise UsageError(f"{folder}: a sweep: --times and --vtk apply to one run; give its folder, "
                         f"e.g. kolk report {folder}/<variant>")
    s = read_sweep(folder)
    variants, curves = [], []
    for v in s["variants"]:
        v = dict(v)
        c = None
        if v["status"] == "finished":
            try:
                v["cost"], v["results"], c = _variant(folder / v["folder"])
            except SceneError as e:
                v["error"] = " ".join(str(e).split())
        variants.append(v)
        curves.append(c)
    names = list(dict.fromkeys(n for v in variants for n in v.get("results", {})))
    by_values: dict[str, list[int]] = {}
    for i, v in enumerate(variants):
        by_values.setdefault(json.dumps(list(v["values"].values()), default=str), []).append(i)
    groups = [_group([variants[i] for i in idx], names) for idx in by_values.values()]
    ensemble = s["ensemble"] > 1 or any(len(idx) > 1 for idx in by_values.values())
    colour = {i: g for g, idx in enumerate(by_values.values()) for i in idx}
    labels = [_label(g["values"], s["keys"]) for g in groups]
    heads = [n for n in names if _headline(n)]
    figures = [_vs_key(folder, key, s["keys"], groups, heads) for key in [*s["keys"], "wall_s"]]
    figures += _scour_overlays(folder, curves, colour, labels)
    figures += _bed_overlays(folder, curves, colour, labels)
    result = {"sweep": str(folder), "scene": s["scene"], "keys": s["keys"], "ensemble": s["ensemble"],
              "variants": variants, "groups": groups, "results": names,
              "figures": [str(f) for f in figures if f is not None]}
    header, rows = _table(s["keys"], variants, groups, names, ensemble)
    result["table"] = str(_write_csv(folder / "sweep_results.csv", header, rows))
    result["summary"] = str(_write_markdown(folder / "sweep_report.md", result, header, rows))
    return result


def _cell(x) -> str:
    """A CSV cell: numbers at full precision (they read back the same), empty for none."""
    if x is None:
        return ""
    if isinstance(x, float):
        return repr(x)
    return x if isinstance(x, str) else json.dumps(x)


def _table(keys: list[str], variants: list[dict], groups: list[dict], names: list[str], ensemble: bool):
    """Header and rows (raw values) of the results table: one row per group with mean, std, min,
    max of each result when there is an ensemble, else one row per variant."""
    cost = [k for k in COST if any(k in v.get("cost", {}) for v in variants)]
    if ensemble:
        header = [*keys, "members", "status", *cost, *(f"{n}_{st}" for n in names for st in STATS)]
        rows = [[*g["values"].values(), g["n"], g["status"], *(g["cost"].get(k) for k in cost),
                 *(g["results"][n][st] if g["results"] else None for n in names for st in STATS)] for g in groups]
    else:
        header = [*keys, "members", "status", *cost, *names]
        rows = [[*v["values"].values(), int("results" in v), _shown_status(v),
                 *(v.get("cost", {}).get(k) for k in cost),
                 *(v["results"].get(n, math.nan) if "results" in v else None for n in names)] for v in variants]
    return header, rows


def _write_csv(path: Path, header: list[str], rows: list[list]) -> Path:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    w.writerows([[_cell(x) for x in row] for row in rows])
    atomic_write_text(path, buf.getvalue())
    return path


def _short(keys: list[str]) -> dict[str, str]:
    """Each key by its last word (thruster_power for components.ship.thruster_power) where that is unique."""
    last = {k: re.split(r"[.:]", k)[-1] for k in keys}
    return {k: w if list(last.values()).count(w) == 1 else k for k, w in last.items()}


def _label(values: dict, keys: list[str], leave_out: str | None = None) -> str:
    short = _short(keys)
    return ", ".join(f"{short[k]}={_value(values[k])}" for k in keys if k != leave_out) or "all"


def _value(x) -> str:
    return f"{x:g}" if _number(x) else str(x)


def _file_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=+-]", "_", text)


def _vs_key(folder: Path, key: str, keys: list[str], groups: list[dict], names: list[str]) -> Path | None:
    """sweep_vs_<key>.png: one panel per headline result against the key (or against the cost,
    key "wall_s": accuracy against wall time), a line for each set of the other keys' values;
    markers at the ensemble mean, error bars from min to max."""
    done = [g for g in groups if g["n"] and (key in g["values"] or key in g["cost"])]
    if not done or not names:
        return None
    plt = pyplot()

    def value(g):
        return g["values"][key] if key in g["values"] else g["cost"][key]

    xs = [value(g) for g in done]
    what = "the wall time of a run [s]" if key == "wall_s" else key
    if len(set(map(str, xs))) < 2:
        return None  # one value: nothing to plot against
    numeric = all(_number(x) for x in xs)
    order = list(dict.fromkeys(map(str, xs)))
    pos = (lambda x: float(x)) if numeric else (lambda x: float(order.index(str(x))))
    lines: dict[str, list[dict]] = {}
    for g in done:
        lines.setdefault(_label(g["values"], keys, leave_out=key), []).append(g)
    cols = min(2, len(names))
    rows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.5 * cols, 3.4 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names):
        for label, gs in lines.items():
            gs = sorted(gs, key=lambda g: pos(value(g)))
            x = np.array([pos(value(g)) for g in gs])
            r = [g["results"][name] for g in gs]
            mean = np.array([q["mean"] for q in r])
            err = np.array([[q["mean"] - q["min"] for q in r], [q["max"] - q["mean"] for q in r]])
            ax.errorbar(x, mean, yerr=err if np.nanmax(err, initial=0) > 0 else None, marker="o", ms=4,
                        capsize=3, lw=1.2, label=label if len(lines) > 1 else None)
        ax.set_title(name, fontsize=9)
        ax.set_ylabel("[s]" if name.endswith("_s") else "[m]")
        ax.grid(alpha=0.3)
        if not numeric:
            ax.set_xticks(range(len(order)), order)
        elif min(xs) > 0 and max(xs) >= 100 * min(xs):
            ax.set_xscale("log")
        ax.set_xlabel(what)
        lo, hi = ax.get_ylim()  # at least 2 % of the values' size: a spread at round-off level stays flat
        half = max(hi - lo, 0.02 * max(abs(lo), abs(hi))) / 2
        ax.set_ylim((lo + hi) / 2 - half, (lo + hi) / 2 + half)
        ax.ticklabel_format(axis="y", useOffset=False)
        if len(lines) > 1:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    fig.suptitle("results against " + what + (" (ensembles: mean, bars min to max)"
                                             if any(g["n"] > 1 for g in done) else ""), fontsize=10)
    fig.tight_layout()
    return save_figure(fig, folder / f"sweep_vs_{_file_name(key)}.png")


def _colour(k: int, n: int):
    return f"C{k % 10}" if n <= 10 else pyplot().get_cmap("viridis")(k / max(1, n - 1))


def _scour_overlays(folder: Path, curves, colour, labels) -> list[Path]:
    """sweep_scour_<probe>.png: the scour series of every finished variant at one probe."""
    plt = pyplot()
    probes = list(dict.fromkeys(p for c in curves if c for p in c["scour"]))
    out = []
    for probe in probes:
        fig, ax = plt.subplots(figsize=(8, 4))
        seen = set()
        for i, c in enumerate(curves):
            if c and probe in c["scour"]:
                t, v = c["scour"][probe]
                g = colour[i]
                ax.plot(t, v, color=_colour(g, len(labels)), lw=1.0, label=None if g in seen else labels[g])
                seen.add(g)
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_title(f"scour at {probe}, every variant", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("scour depth [m] (+ eroded)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        out.append(save_figure(fig, folder / f"sweep_scour_{_file_name(probe)}.png"))
    return out


def _bed_overlays(folder: Path, curves, colour, labels) -> list[Path]:
    """sweep_bed_profiles[_<component>].png: the final bed of every finished variant (3D: along
    the centre line in y), and its scour."""
    plt = pyplot()
    parts = list(dict.fromkeys(p for c in curves if c for p in c["bed"]))
    out = []
    for part in parts:
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True, height_ratios=(2, 1))
        seen = set()
        for i, c in enumerate(curves):
            if not (c and part in c["bed"]):
                continue
            b, x, level = c["bed"][part]
            g, rgb = colour[i], _colour(colour[i], len(labels))
            if g not in seen:
                top.plot(x, level[0], color=rgb, lw=0.8, ls="--")
            top.plot(x, level[-1], color=rgb, lw=1.0, label=None if g in seen else labels[g])
            bottom.plot(x, level[0] - level[-1], color=rgb, lw=1.0)
            seen.add(g)
        where = " along the centre line in y" if len(b.axes) == 2 else ""
        top.set_title(f"final bed{where}{f' ({part})' if part else ''}, every variant (dashed: initial)", fontsize=9)
        top.set_ylabel("bed level [m]")
        top.legend(fontsize=7)
        scour_axes(bottom, top)
        fig.tight_layout()
        out.append(save_figure(fig, folder / f"sweep_bed_profiles{'_' + _file_name(part) if part else ''}.png"))
    return out


def _md_cell(x) -> str:
    if x is None:
        return ""
    return _f(x) if _number(x) else str(x).replace("|", "\\|")


def _write_markdown(path: Path, r: dict, header: list[str], rows: list[list]) -> Path:
    done = sum("results" in v for v in r["variants"])
    ensemble = f"; ensembles of {r['ensemble']} members" if r["ensemble"] > 1 else ""
    lines = [f"# Sweep report: {r['sweep']}", "",
             f"Scene {r['scene'] or 'not named'}; swept: {', '.join(r['keys']) or 'nothing'}{ensemble}; "
             f"{len(r['variants'])} variants, {done} finished. Table: {Path(r['table']).name}.", ""]
    if any(h.endswith("_mean") for h in header):
        keep = [i for i, h in enumerate(header) if not h.endswith(("_std", "_min", "_max"))]
        shown = [header[i].removesuffix("_mean") for i in keep]
        cells = []
        for row in rows:
            out = []
            for i in keep:
                if header[i].endswith("_mean") and row[i] is not None:
                    mean, std, lo, hi = row[i:i + 4]
                    out.append(f"{_f(mean)} ± {_f(std)} ({_f(lo)} to {_f(hi)})")
                else:
                    out.append(_md_cell(row[i]))
            cells.append(out)
        lines.append("Ensembles: mean ± standard deviation (n - 1) (min to max) over the finished members.")
        lines.append("")
    else:
        shown, cells = header, [[_md_cell(x) for x in row] for row in rows]
    lines += ["| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]
    lines += ["| " + " | ".join(row) + " |" for row in cells]
    lines += ["", "Wave height: max - min of the surface level over the second half of the record. "
              "Bed: deepest scour and highest deposit on the final bed (bed/bed.h5 of each variant).", ""]
    lines += [f"![{Path(f).stem}]({os.path.relpath(f, path.parent)})" for f in r["figures"]] + [""]
    atomic_write_text(path, "\n".join(lines))
    return path


def describe_sweep(r: dict) -> str:
    """A short table: each variant group's values, status and headline results."""
    heads = [n for n in r["results"] if _headline(n)]
    keys = r["keys"]
    short = _short(keys)
    table = [[*(short[k] for k in keys), "n", *heads, "status"]]
    for g in r["groups"]:
        res = [(_f(q["mean"]) + (f" ± {_f(q['std'], '', 2)}" if q["n"] > 1 else "")) if (q := g["results"].get(n))
               else "" for n in heads]
        table.append([*(_value(v) for v in g["values"].values()), str(g["n"]), *res, g["status"]])
    widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    done = sum("results" in v for v in r["variants"])
    ensemble = f" (ensembles of {r['ensemble']})" if r["ensemble"] > 1 else ""
    scene = f" of {r['scene']}" if r["scene"] else ""
    lines = [f"{r['sweep']}: sweep{scene}, {len(r['variants'])} variants, {done} finished{ensemble}; "
             "results in m, times (t_floor_s: when a probe first reached the floor) in s"]
    lines += ["  " + "  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in table]
    lines += [f"figure: {f}" for f in r["figures"]]
    lines += [f"table: {r['table']}", f"summary: {r['summary']}"]
    return "\n".join(lines)
