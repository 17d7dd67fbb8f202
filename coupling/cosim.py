"""Coupled scenes: [coupling], [components.<name>] and connections, loaded and checked before any step.

    [coupling]
    name = "ship_damping"          # optional; default: the file name
    macro_step = 1.0               # H [s]
    end_time = 600.0               # [s], a whole number of macro steps after start_time
    order = "gauss-seidel"         # or "jacobi" (coupling.master)
    inputs = "hold"                # or "extrapolate" (coupling.master)
    sequence = ["ship", "fluid"]   # optional; default: the order of the [components.*] tables
    record = ["fluid.gauge_14m"]   # optional: outputs recorded without feeding an input

    [components.ship]
    type = "ship"                  # coupling.components: ship, fmu, paddle, damping, or a registered type

    connections = ["ship.velocity -> fluid.velocity", "fluid.force -> ship.hydro_force"]

(In TOML, `connections` must come before the first table, or it belongs to that table.)
run_cosim writes every connection's signal, and every recorded output, to <out>/timeseries.h5.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np
from tqdm import tqdm

from coupling.component import Component
from coupling.components import build_component
from coupling.connections import Connection, Probe, parse_connections, parse_records
from coupling.master import INPUT_MODES, ORDERS, Master, MasterSettings, SignalRecord
from sph_core.atomic import atomic_write_json
from sph_core.output import write_h5
from sph_core.runlog import RunLog, peak_rss_bytes
from sph_core.schema import SceneError, Table, read_toml

DEFAULT_ORDER = "gauss-seidel"  # coupling order when [coupling] names none
DEFAULT_INPUTS = "hold"  # input treatment inside a macro step when [coupling] names none
DEFAULT_START_TIME = 0.0  # start of the coupled run [s]
SIGNALS_FILE = "timeseries.h5"  # the run's time series of exchanged signals, in the output folder
LOG_LINES = 20  # progress lines in run.log over a run
_WHOLE_STEPS = 1e-9  # relative slack for end_time - start_time being a whole number of macro steps [-]


@dataclass
class CoSim:
    """A checked coupled scene: its components (made, not yet initialised), connections and settings."""

    name: str
    source: str
    settings: MasterSettings
    components: dict[str, Component]
    connections: list[Connection]
    description: str = ""
    records: list[Probe] = field(default_factory=list)

    @property
    def end_time(self) -> float:
        return self.settings.time(self.settings.steps)


def _settings(t: Table, names: list[str]) -> MasterSettings:
    H = t.number("macro_step", positive=True)
    start = t.number("start_time", DEFAULT_START_TIME)
    end = t.number("end_time")
    if not end > start:
        raise t.fail("end_time", end, f"must exceed start_time = {start:g} s")
    steps = round((end - start) / H)
    if abs(steps * H - (end - start)) > _WHOLE_STEPS * max(1.0, abs(end)):
        raise t.fail("end_time", end, f"end_time - start_time must be a whole number of macro steps {H:g} s")
    order = t.string("order", DEFAULT_ORDER, choices=ORDERS)
    inputs = t.string("inputs", DEFAULT_INPUTS, choices=INPUT_MODES)
    sequence = t.raw("sequence", names)
    if not (isinstance(sequence, list) and all(isinstance(s, str) for s in sequence)):
        raise t.fail("sequence", sequence, "expected a list of component names")
    if sorted(sequence) != sorted(names):
        raise t.fail("sequence", sequence, f"must name each component exactly once (components: {', '.join(names)})")
    return MasterSettings(H, steps, tuple(sequence), order, inputs, start)


def cosim_from_dict(data: Mapping, source: str = "<scene>", base_dir: str | Path = ".") -> CoSim:
    """Check a parsed coupled scene and make its components; every failure is a one-line SceneError."""
    root = Table(dict(data), source)
    coupling = root.table("coupling")
    name = coupling.string("name", Path(source).stem)
    description = coupling.string("description", "")
    tables = root.table("components")
    names = list(tables.data)
    if not names:
        raise SceneError(f"{source}: components: at least one [components.<name>] table is needed")
    settings = _settings(coupling, names)
    record = coupling.raw("record", [])
    coupling.done()
    components = {n: build_component(n, tables.table(n), Path(base_dir)) for n in names}
    tables.done()
    connections = parse_connections(root.raw("connections", []), components, source)
    records = parse_records(record, components, source)
    root.done()
    return CoSim(name, source, settings, components, connections, description, records)


def load_cosim(scene: str | Path | Mapping) -> CoSim:
    """A coupled scene from a TOML file, or from an already parsed dict (paths relative to the cwd)."""
    if isinstance(scene, Mapping):
        return cosim_from_dict(scene)
    path = Path(scene)
    return cosim_from_dict(read_toml(path), str(path), path.parent)


def write_signals(path: Path, cosim: CoSim, record: SignalRecord) -> None:
    """The exchanged signals as HDF5 datasets named by connection label, plus "time"; atomic."""
    s = cosim.settings
    attrs = {"scene": cosim.name, "macro_step": s.macro_step, "order": s.order, "inputs": s.inputs,
             "sequence": json.dumps(list(s.sequence)),
             "units": json.dumps({c.label: c.unit for c in [*cosim.connections, *cosim.records]} | {"time": "s"})}
    write_h5(path, record.arrays(), attrs)


def run_cosim(cosim: CoSim, out: str | Path | None = None, progress: bool = False) -> dict[str, np.ndarray]:
    """Run the coupled scene; return {"time": ..., label: ...}. With `out`, write <out>/timeseries.h5,
    <out>/run.log and <out>/run.json, also when the run fails part way (what was exchanged until
    then), and give every component the folder <out>/<name> for its own files (Component.set_output:
    SPH snapshots). progress: a bar on stderr."""
    record = SignalRecord([*cosim.connections, *cosim.records])
    s = cosim.settings
    log = None
    if out is not None:
        log = RunLog(out, cosim.source)
        for name, component in cosim.components.items():
            component.set_output(Path(out) / name)
    bar = tqdm(total=cosim.end_time - s.start_time, unit="s", disable=not progress, file=sys.stderr,
               mininterval=0.5, bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s [{elapsed}<{remaining}]")
    t0 = time.perf_counter()
    summary = {"scene": cosim.name, "source": cosim.source, "components": sorted(cosim.components),
               "macro_step": s.macro_step, "status": "running"}
    every = max(1, s.steps // LOG_LINES)

    def on_step(t: float) -> None:
        bar.update(t - s.start_time - bar.n)
        k = round((t - s.start_time) / s.macro_step)
        if log is not None and k % every == 0:
            log.info("t = %.6g s, macro step %d of %d, wall %.1f s", t, k, s.steps, time.perf_counter() - t0)

    try:
        Master(cosim.components, cosim.connections, s, cosim.records).run(record, on_step=on_step)
        summary["status"] = "finished"
    except BaseException as e:
        summary["status"] = f"failed: {type(e).__name__}: {e}"
        raise
    finally:
        bar.close()
        if out is not None:
            write_signals(Path(out) / SIGNALS_FILE, cosim, record)
            times = record.arrays()["time"]
            summary.update(macro_steps=int(times.size - 1), sim_time=float(times[-1]) if times.size else s.start_time,
                           wall_s=time.perf_counter() - t0, peak_rss_bytes=peak_rss_bytes(), out=str(out))
            stats = [x for x in (c.particle_stats() for c in cosim.components.values()) if x is not None]
            if stats:  # the particle components' size and steps
                n, steps = sum(x["particles"] for x in stats), sum(x["steps"] for x in stats)
                summary.update(particles=n, steps=steps, particle_steps_per_s=n * steps / max(summary["wall_s"], 1e-9),
                               particles_removed=sum(x["removed"] for x in stats))
            atomic_write_json(Path(out) / "run.json", summary)
            log.info("%s: %d macro steps to t = %.6g s in %.2f s, peak memory %.0f MB", summary["status"],
                     summary["macro_steps"], summary["sim_time"], summary["wall_s"], summary["peak_rss_bytes"] / 1e6)
            log.close()
    return record.arrays()
