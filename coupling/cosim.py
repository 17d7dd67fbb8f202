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
import math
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
from coupling.checkpoint import fingerprint, read_cosim_checkpoint, write_cosim_checkpoint
from coupling.master import INPUT_MODES, ORDERS, Master, MasterSettings, MasterState, SignalRecord
from sph_core.atomic import atomic_write_json, remove_temporaries
from sph_core.checkpoint import CHECKPOINT, CheckpointClock, stopped_status
from sph_core.interrupt import Interrupted, failure_status
from sph_core.output import write_h5
from sph_core.runlog import RunLog, peak_rss_bytes
from sph_core.schema import SceneError, Table, UsageError, read_toml

DEFAULT_ORDER = "gauss-seidel"  # coupling order when [coupling] names none
DEFAULT_INPUTS = "hold"  # input treatment inside a macro step when [coupling] names none
DEFAULT_START_TIME = 0.0  # start of the coupled run [s]
SIGNALS_FILE = "timeseries.h5"  # the run's time series of exchanged signals, in the output folder
LOG_LINES = 20  # progress lines in run.log over a run
_WHOLE_STEPS = 1e-9  # relative slack for end_time - start_time being a whole number of macro steps [-]
MACRO_STEP_MIN = 1.0e-6  # shortest macro step [s]: components sub-cycle within one, so shorter only adds exchanges
TIME_MAX = 1.0e6  # largest |start_time| and end_time [s]: 11.6 days, the SPH scene's end_time bound too
MAX_MACRO_STEPS = 10_000_000  # most macro steps a run takes: a day at H = 0.01 s is 8.6e6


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
    fingerprint: str = ""  # of what the steps depend on (coupling.checkpoint.fingerprint)
    checkpoint_every: float | None = None  # [coupling] checkpoint_every [s of wall time]; None: not set

    @property
    def end_time(self) -> float:
        return self.settings.time(self.settings.steps)


def _settings(t: Table, names: list[str]) -> MasterSettings:
    H = t.number("macro_step", positive=True, min=MACRO_STEP_MIN, unit="s",
                 why="components sub-cycle within a macro step: a shorter one only adds exchanges")
    bounds = dict(min=-TIME_MAX, max=TIME_MAX, unit="s", why="11.6 days; the longest shipped scene runs 190 s")
    start = t.number("start_time", DEFAULT_START_TIME, **bounds)
    end = t.number("end_time", **bounds)
    if not end > start:
        raise t.fail("end_time", end, f"must exceed start_time = {start:g} s")
    count = (end - start) / H
    if count > MAX_MACRO_STEPS + 0.5:
        raise t.fail("macro_step", t.raw("macro_step"), f"would take {count:,.0f} macro steps from start_time = "
                     f"{start:g} s to end_time = {end:g} s: a run takes at most {MAX_MACRO_STEPS:,}")
    if not _whole_steps(H, start, end):
        raise t.fail("end_time", end, f"end_time - start_time must be a whole number of macro steps {H:g} s")
    order = t.string("order", DEFAULT_ORDER, choices=ORDERS)
    inputs = t.string("inputs", DEFAULT_INPUTS, choices=INPUT_MODES)
    sequence = t.raw("sequence", names)
    if not (isinstance(sequence, list) and all(isinstance(s, str) for s in sequence)):
        raise t.fail("sequence", sequence, "expected a list of component names")
    if sorted(sequence) != sorted(names):
        raise t.fail("sequence", sequence, f"must name each component exactly once (components: {', '.join(names)})")
    return MasterSettings(H, round(count), tuple(sequence), order, inputs, start)


def _whole_steps(H: float, start: float, end: float) -> bool:
    """Whether end - start is a whole number of macro steps H, up to round-off."""
    count = (end - start) / H
    return math.isfinite(count) and abs(round(count) * H - (end - start)) <= _WHOLE_STEPS * max(1.0, abs(end))


def _head(data: Mapping, source: str) -> tuple[Table, Table, Table, MasterSettings]:
    """The scene's root, [coupling] and [components] tables, and the master's settings, checked."""
    root = Table(dict(data), source)
    coupling = root.table("coupling")
    tables = root.table("components")
    names = list(tables.data)
    if not names:
        raise SceneError(f"{source}: components: at least one [components.<name>] table is needed")
    return root, coupling, tables, _settings(coupling, names)



def _coupling_keys(coupling: Table, source: str) -> tuple:
    """[coupling]'s name, description, record and checkpoint_every; any other key refused."""
    out = (coupling.name("name", Path(source).stem), coupling.string("description", ""), coupling.raw("record", []),
           coupling.number("checkpoint_every", None, positive=True))
    coupling.done()
    return out


def cosim_from_dict(data: Mapping, source: str = "<scene>", base_dir: str | Path = ".") -> CoSim:
    """Check a parsed coupled scene and make its components; every failure is a one-line SceneError."""
    root, coupling, tables, settings = _head(data, source)
    names = list(tables.data)
    name, description, record, every = _coupling_keys(coupling, source)
    components = {n: build_component(n, tables.table(n), Path(base_dir)) for n in names}
    tables.done()
    connections = parse_connections(root.raw("connections", []), components, source)
    records = parse_records(record, components, source)
    root.done()
    return CoSim(name, source, settings, components, connections, description, records, fingerprint(data), every)


def with_run_options(data: Mapping, source: str, until: float | None = None, dx=None, vtk: bool = False) -> dict:
    """The parsed coupled scene with `kolk run`'s options applied: --until as [coupling] end_time,
    --dx (a number, or (component, number)) and --vtk on its SPH components. An option that
    cannot apply is a one-line SceneError naming it."""
    data = {**data, "coupling": dict(data.get("coupling", {})),
            "components": {k: dict(v) if isinstance(v, Mapping) else v for k, v in dict(data.get("components", {})).items()}}
    sph = [name for name, table in data["components"].items() if isinstance(table, Mapping) and table.get("type") == "sph"]
    if until is not None:
        H, start = data["coupling"].get("macro_step"), data["coupling"].get("start_time", DEFAULT_START_TIME)
        if isinstance(start, (int, float)) and not until > start:
            raise UsageError(f"{source}: --until = {until:g}: must exceed start_time = {start:g} s")
        if (isinstance(H, (int, float)) and isinstance(start, (int, float)) and H >= MACRO_STEP_MIN
                and until > start and not _whole_steps(H, start, until)):
            raise UsageError(f"{source}: --until = {until:g}: must be start_time = {start:g} s plus a whole "
                             f"number of macro steps of {H:g} s")
        data["coupling"]["end_time"] = until
    if dx is not None:
        name, value = dx if isinstance(dx, tuple) else (None, dx)
        if not value > 0:
            raise UsageError(f"{source}: --dx = {value!r}: must be > 0")
        if not sph:
            raise UsageError(f"{source}: --dx: the scene has no SPH component (components: {', '.join(data['components'])})")
        if name is None and len(sph) > 1:
            raise UsageError(f"{source}: --dx = {value:g}: the scene has SPH components {', '.join(sph)}; "
                             "say which, e.g. --dx NAME=VALUE")
        if name is not None and name not in sph:
            raise UsageError(f"{source}: --dx = {name}={value:g}: no SPH component {name!r} (SPH components: "
                             f"{', '.join(sph) or 'none'})")
        data["components"][name or sph[0]]["dx"] = value
    if vtk:
        if not sph:
            raise UsageError(f"{source}: --vtk: the scene has no SPH component to write ParaView files of")
        for name in sph:
            data["components"][name]["vtk"] = True
    return data


def check_cosim(data: Mapping, source: str, base_dir: str | Path) -> tuple[MasterSettings, list]:
    """Check a parsed coupled scene as far as it can be without building its SPH solvers: the
    master's settings, every component table (non-SPH components are made and dropped); return
    the settings and the SPH components' scenes (loaded at their dx, not built) for the
    pre-flight estimate. The connections' ports are checked when the run builds the components."""
    from coupling.sph_component import sph_scene

    root, coupling, tables, settings = _head(data, source)
    _coupling_keys(coupling, source)
    scenes = []
    for name in tables.data:
        table = tables.table(name)
        if table.raw("type", None) == "sph":
            scenes.append(sph_scene(table, Path(base_dir))[0])
            table.raw("type")
            table.done()
        else:
            build_component(name, table, Path(base_dir)).finalise()  # frees what an FMU unpacked
    connections = root.raw("connections", [])
    if not (isinstance(connections, list) and all(isinstance(c, str) for c in connections)):
        raise root.fail("connections", connections, 'expected a list of "component.port -> component.port"')
    root.done()
    return settings, scenes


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


def _particle_stats(cosim: CoSim) -> list[dict]:
    return [x for x in (c.particle_stats() for c in cosim.components.values()) if x is not None]


def checkpoint_plan(cosim: CoSim, out, every: float | None) -> tuple[bool, str | None]:
    """(whether the run writes checkpoints, a warning to give): a run with an output folder
    does, unless a component cannot (then a warning, or, where checkpoints were asked for
    with `every` or the scene's checkpoint_every, a SceneError naming it)."""
    if out is None:
        return False, None
    problems = [p for p in (c.checkpoint_problem() for c in cosim.components.values()) if p]
    if not problems:
        return True, None
    if every is not None:
        raise UsageError(f"{cosim.source}: --checkpoint-every: checkpoints asked for, but {problems[0]}")
    if cosim.checkpoint_every is not None:
        raise SceneError(f"{cosim.source}: coupling.checkpoint_every: checkpoints asked for, but {problems[0]}")
    return False, f"{problems[0]}; this run writes no checkpoints"


def run_cosim(cosim: CoSim, out: str | Path | None = None, progress: bool = False, *,
              max_steps: int | None = None, resume: bool = False, checkpoint_every: float | None = None,
              stop=None, on_progress=None) -> dict[str, np.ndarray]:
    """Run the coupled scene; return {"time": ..., label: ...}. With `out`, write <out>/timeseries.h5,
    <out>/run.log and <out>/run.json, also when the run fails part way (what was exchanged until
    then), and give every component the folder <out>/<name> for its own files (Component.set_output:
    SPH snapshots). progress: a bar on stderr. Take at most max_steps macro steps.

    Checkpoints (<out>/checkpoint.h5, coupling.checkpoint): after each macro step in which a
    component wrote a snapshot, every checkpoint_every wall seconds (default: the scene's, else
    sph_core.checkpoint.CHECKPOINT_EVERY_S), at the end, after max_steps and when stop() turns
    true (sph_core.interrupt.StopRequest; Interrupted is raised then). With `resume` the run goes
    on from the checkpoint, bit for bit as if it had not stopped; end_time may have grown.
    on_progress(t, end_time), if given, is called after every macro step (kolk sweep's progress)."""
    from sph_core.distributed import world
    from sph_core.distributed.ranks import Quiet, World

    ranks = World(world())  # on several MPI ranks: rank 0 writes; all step the master alike
    record = SignalRecord([*cosim.connections, *cosim.records])
    s = cosim.settings
    checkpoints, warning = checkpoint_plan(cosim, out, checkpoint_every)
    path = None if out is None else Path(out) / CHECKPOINT
    if resume and not (path is not None and path.is_file()):
        raise UsageError(f"{out}: --resume: no {CHECKPOINT} there (a coupled run writes it at each snapshot)")
    log = None
    if out is not None:
        if ranks.root:
            remove_temporaries(Path(out))
        for name, component in cosim.components.items():
            component.set_output(Path(out) / name)
    start = read_cosim_checkpoint(path, cosim, record) if resume else None
    if out is not None:
        log = RunLog(out, cosim.source, append=resume) if ranks.root else Quiet()
        if warning and ranks.root:
            print(f"kolk: warning: {warning}", file=sys.stderr)
            log.info("warning: %s", warning)
    bar = tqdm(total=cosim.end_time - s.start_time, unit="s", disable=not (progress and ranks.root), file=sys.stderr,
               mininterval=0.5, bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s [{elapsed}<{remaining}]")
    t0 = time.perf_counter()
    summary = {"scene": cosim.name, "source": cosim.source, "components": sorted(cosim.components),
               "macro_step": s.macro_step, "status": "running", "checkpoints": checkpoints}
    if start is not None:
        summary["resumed_from"] = s.time(start.n)
        log.info("resumed from %s at t = %.6g s, macro step %d", path, s.time(start.n), start.n)
        bar.update(s.time(start.n) - s.start_time)
    every = max(1, s.steps // LOG_LINES)
    steps0 = sum(x["steps"] for x in _particle_stats(cosim))  # of earlier runs, when resumed
    clock = CheckpointClock(checkpoint_every if checkpoint_every is not None else cosim.checkpoint_every)
    first = 0 if start is None else start.n
    last = MasterState(first, {}, None)
    seen = {name: c.snapshots for name, c in cosim.components.items()}
    halt = False  # stop() as seen after the latest macro step, whose state the checkpoint holds
    stop = None if stop is None else ranks.agreed(stop)

    def save(state: MasterState) -> None:
        if ranks.root:
            write_signals(Path(out) / SIGNALS_FILE, cosim, record)
        write_cosim_checkpoint(path, cosim, state, record, write=ranks.root)  # collective on several ranks
        clock.mark()

    def on_step(state: MasterState) -> None:
        nonlocal halt, last
        last = state
        t = s.time(state.n)
        bar.update(t - s.start_time - bar.n)
        if on_progress is not None:
            on_progress(t, cosim.end_time)
        if log is not None and state.n % every == 0:
            log.info("t = %.6g s, macro step %d of %d, wall %.1f s", t, state.n, s.steps, time.perf_counter() - t0)
        halt = stop is not None and stop()
        ending = halt or state.n == s.steps or (max_steps is not None and state.n - first >= max_steps)
        grew = any(c.snapshots != seen[name] for name, c in cosim.components.items())
        seen.update({name: c.snapshots for name, c in cosim.components.items()})
        if checkpoints and (ending or grew or ranks.first(clock.due())):
            save(state)

    failure = None
    try:
        Master(cosim.components, cosim.connections, s, cosim.records).run(
            record, on_step=on_step, start=start, max_steps=max_steps, stop=lambda: halt)
        t_last = s.time(last.n)
        if halt and last.n < s.steps:
            raise Interrupted(getattr(stop, "signum", None), t_last, out, checkpoints)
        summary["status"] = "finished" if last.n == s.steps else stopped_status(
            t_last, f"after {last.n - first} macro steps (--steps)", checkpoints)
    except BaseException as e:
        failure = e
        summary["status"] = failure_status(e, s.time(last.n))
        raise
    finally:
        bar.close()
        together = ranks.together(failure)  # every rank is here: collective calls are safe
        if out is not None:
            if ranks.root:
                write_signals(Path(out) / SIGNALS_FILE, cosim, record)
            rss = ranks.max(peak_rss_bytes()) if together else peak_rss_bytes()
            summary.update(macro_steps=last.n - first, sim_time=s.time(last.n),
                           wall_s=time.perf_counter() - t0, peak_rss_bytes=rss, out=str(out))
            if ranks.comm is not None:
                summary["ranks"] = ranks.comm.size
            stats = _particle_stats(cosim) if together else []
            if stats:  # the particle components' size and steps (of this run)
                n, steps = sum(x["particles"] for x in stats), sum(x["steps"] for x in stats) - steps0
                summary.update(particles=n, steps=steps, particle_steps_per_s=n * steps / max(summary["wall_s"], 1e-9),
                               particles_removed=sum(x["removed"] for x in stats))
            if ranks.root:
                atomic_write_json(Path(out) / "run.json", summary)
            log.info("%s: %d macro steps to t = %.6g s in %.2f s, peak memory %.0f MB", summary["status"],
                     summary["macro_steps"], summary["sim_time"], summary["wall_s"], summary["peak_rss_bytes"] / 1e6)
            for x in stats:
                if x["steps_by_threads"]:
                    log.info("SPH steps at each thread count (this run): %s", x["steps_by_threads"])
            log.close()
    return record.arrays()
