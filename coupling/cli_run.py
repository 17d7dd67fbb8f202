"""`kolk run`: options checked and applied to plain and coupled scenes alike, the pre-flight
estimate (sph_core.preflight) before anything is allocated, and an output folder that holds a
run kept unless --resume or --overwrite says otherwise."""
from __future__ import annotations

import argparse
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

from sph_core.checkpoint import CHECKPOINT
from sph_core.interrupt import StopRequest
from sph_core.schema import UsageError

RUN_FILES = ("run.json", CHECKPOINT, "timeseries.h5")  # an output folder holding any holds a run
RUN_OUTPUTS = (*RUN_FILES, "run.log", "particles.pvd", "snapshots", "vtk")


def is_coupled(path: Path) -> bool:
    from sph_core.schema import read_toml

    return "coupling" in read_toml(path)


def spacing(text: str):
    """--dx: a number, or NAME=NUMBER for one SPH component of a coupled scene."""
    name, _, value = text.rpartition("=")
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--dx = {text!r}: expected a spacing [m], or NAME=SPACING") from None
    return (name, number) if name else number


def assignment(text: str):
    """--set KEY=VALUE: (dotted path, TOML value), sph_core.overrides."""
    from sph_core.overrides import parse_assignment, parse_value
    from sph_core.schema import SceneError

    try:
        key, value = parse_assignment(text)
        return key, parse_value(value)
    except SceneError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def wall_seconds(text: str) -> float:
    """--checkpoint-every: seconds, or a number with s, min or h."""
    for unit, factor in (("ms", 1e-3), ("min", 60.0), ("h", 3600.0), ("s", 1.0), ("", 1.0)):
        if text.endswith(unit):
            try:
                value = float(text[: len(text) - len(unit)]) * factor
            except ValueError:
                break
            if value > 0:
                return value
            break
    raise argparse.ArgumentTypeError(f"--checkpoint-every = {text!r}: expected a wall time > 0, e.g. 300, 300s, 5min, 1h")


def set_threads(args) -> None:
    if args.threads is None:
        return
    import numba

    if not 1 <= args.threads <= numba.config.NUMBA_NUM_THREADS:
        raise UsageError(f"--threads = {args.threads}: must be between 1 and {numba.config.NUMBA_NUM_THREADS} "
                         "(the cores numba sees)")
    numba.set_num_threads(args.threads)


def check_out(args, out: Path) -> None:
    """Refuse an --out that holds a run unless --resume goes on with it or --overwrite replaces
    it (clear_out, once the run's components are built)."""
    if args.resume and args.overwrite:
        raise UsageError(f"{out}: --resume and --overwrite: go on with the run there, or replace it, not both")
    held = [name for name in RUN_FILES if (out / name).exists()]
    if held and not (args.resume or args.overwrite):
        raise UsageError(f"{out}: holds a run ({', '.join(held)}): --resume goes on with it, --overwrite "
                         "replaces it, or give another --out")


def clear_out(args, out: Path, components: tuple = ()) -> None:
    """With --overwrite: the run outputs in out, and in the coupled run's `components` folders."""
    if not args.overwrite:
        return
    plain = [n for n in components if isinstance(n, str) and n and "/" not in n and "." not in n]
    for folder in [out, *(out / name for name in plain)]:
        for name in RUN_OUTPUTS:
            target = folder / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()


def preflight(args, scenes: list, end_time: float, macro_steps: int | None = None) -> dict:
    """The estimate of a run of `scenes` to end_time; refused (with it) where it exceeds the
    machine's memory or the step limit, unless --force; with --dry-run also a wall-time guess."""
    from sph_core import preflight as pf

    estimates = [pf.estimate(scene, end_time) for scene in scenes]
    total = {"particles": sum(e.particles for e in estimates), "memory_bytes": sum(e.memory_bytes for e in estimates),
             "steps": max((e.steps for e in estimates), default=0),
             "dt": min((e.dt for e in estimates), default=None), "end_time": end_time}
    if macro_steps is not None:
        total["macro_steps"] = macro_steps
    why = pf.problem(estimates, macro_steps) if estimates else None
    said = (f"{total['particles']:,} particles, {total['memory_bytes'] / 1e9:.2f} GB, {total['steps']:,} steps"
            + (f", {macro_steps:,} macro steps" if macro_steps is not None else ""))
    if why and not (args.force or args.dry_run):
        raise UsageError(f"{args.scene}: the run {why} (estimate: {said}); --dry-run shows the estimate, "
                         "--force runs it all the same")
    total["problem"] = why
    return total


def dry_run(args, total: dict, dim: int) -> int:
    """Print the estimate with a wall-time guess from this machine's speed on a small dam break."""
    from coupling.cli import print_result
    from sph_core.bench import bench

    if not total["particles"]:
        return print_result(args, total, lambda r: f"{args.scene}: no particles to estimate"
                            + (f"; {r['macro_steps']:,} macro steps" if "macro_steps" in r else ""))
    measured = bench(particles=3000, case="dambreak3d" if dim == 3 else "dambreak", steps=20, threads=args.threads)
    speed = measured["particle_steps_per_s"]
    total.update(measured_particle_steps_per_s=speed, wall_s_guess=total["particles"] * total["steps"] / speed)
    return print_result(args, total, lambda r: (
        f"{args.scene}: {r['particles']:,} particles, about {r['memory_bytes'] / 1e9:.2f} GB of memory, "
        f"{r['steps']:,} steps of {r['dt']:.3g} s to t = {r['end_time']:g} s"
        + (f" ({r['macro_steps']:,} macro steps)" if "macro_steps" in r else "")
        + f"; at this machine's {speed / 1e6:.2f} M particle-steps/s about {r['wall_s_guess'] / 60:.1f} min"
        + (f"; refused without --force: it {r['problem']}" if r["problem"] else "")))


@dataclass
class Prepared:
    """A `kolk run` checked before any work: what it runs, to where, its pre-flight estimate."""

    scene: object  # a plain Scene, or a coupled scene's parsed data with the options applied
    coupled: bool
    out: Path
    total: dict
    scenes: list  # the SPH scenes it builds, loaded and checked, not built
    end_time: float  # [s], where the run ends
    fingerprints: dict  # what its checkpoint.h5 names: dataset -> fingerprint (sph_core/coupling.checkpoint)


def prepare(args) -> Prepared:
    """Everything `kolk run` checks before it allocates anything: options, the scene with its
    --set values, the estimate, the output folder (sph_core.preflight, check_out); nothing is
    written or removed."""
    from coupling.checkpoint import fingerprint as cosim_fingerprint
    from coupling.cosim import check_cosim, with_run_options
    from sph_core.checkpoint import fingerprint
    from sph_core.overrides import apply_all
    from sph_core.scene import load_scene
    from sph_core.schema import read_toml

    if args.steps is not None and args.steps < 1:
        raise UsageError(f"{args.scene}: --steps = {args.steps}: must be >= 1")
    set_threads(args)
    if is_coupled(args.scene):
        data = apply_all(read_toml(args.scene), args.set or (), str(args.scene))
        data = with_run_options(data, str(args.scene), until=args.until, dx=args.dx, vtk=args.vtk)
        s, scenes = check_cosim(data, str(args.scene), args.scene.parent)
        total = preflight(args, scenes, s.time(s.steps) - s.start_time, s.steps)
        out = args.out or Path("runs") / args.scene.stem
        if not args.dry_run:
            check_out(args, out)
        sph = [n for n, t in data["components"].items() if isinstance(t, dict) and t.get("type") == "sph"]
        prints = {"scene": cosim_fingerprint(data),
                  **{f"components/{n}/solver/scene": fingerprint(x) for n, x in zip(sph, scenes)}}
        return Prepared(data, True, out, total, scenes, s.time(s.steps), prints)
    if isinstance(args.dx, tuple):
        raise UsageError(f"{args.scene}: --dx = {args.dx[0]}={args.dx[1]:g}: a plain scene has one spacing; give a number")
    scene = load_scene(args.scene, args.set or ()).with_overrides(dx=args.dx, end_time=args.until, vtk=args.vtk or None)
    total = preflight(args, [scene], scene.end_time)
    out = args.out or Path("runs") / scene.name
    if not args.dry_run:
        check_out(args, out)
    return Prepared(scene, False, out, total, [scene], scene.end_time, {"state/scene": fingerprint(scene)})


def execute(run: Prepared, args, stop, on_progress=None) -> dict:
    """Run what prepare() checked, an --overwrite'n run's outputs removed once its components
    are built (a scene that fails to build leaves them); return run.json's summary."""
    if run.coupled:
        from coupling.cosim import cosim_from_dict, run_cosim
        from sph_core.distributed import world

        cosim = cosim_from_dict(run.scene, str(args.scene), args.scene.parent)
        comm = world()
        if comm is None or comm.rank == 0:
            clear_out(args, run.out, tuple(cosim.components))
        if comm is not None:
            comm.Barrier()  # the folders cleared before any rank writes
        run_cosim(cosim, out=run.out, progress=not args.quiet, max_steps=args.steps, resume=args.resume,
                  checkpoint_every=args.checkpoint_every, stop=stop, on_progress=on_progress)
        if comm is not None and comm.rank != 0:
            return {}  # rank 0 wrote run.json and prints
        return json.loads((Path(run.out) / "run.json").read_text())  # written by run_cosim
    from sph_core.distributed import world
    from sph_core.run import run_scene
    from sph_core.solver import Solver

    comm = world()
    solver = Solver(run.scene, comm)
    if comm is None or comm.rank == 0:
        clear_out(args, run.out)
    if comm is not None:
        comm.Barrier()  # the folder cleared before any rank reads or writes it
    return run_scene(run.scene, run.out, solver=solver, max_steps=args.steps, progress=not args.quiet, resume=args.resume,
                     checkpoint_every=args.checkpoint_every, stop=stop, on_progress=on_progress)


def describe_run(summary: dict) -> str:
    r = summary
    if "components" in r:
        return (f"coupled run of {', '.join(r['components'])}: {r['macro_steps']} macro steps "
                f"to t = {r['sim_time']:.4g} s in {r['wall_s']:.1f} s; {r['status']}; output in {r['out']}")
    return (f"{r['particles']} particles, {r['steps']} steps to t = {r['sim_time']:.4g} s in {r['wall_s']:.1f} s "
            f"({r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s); {r['status']}; output in {r['out']}")


def cmd_run(args) -> int:
    from coupling.cli import print_result

    from sph_core.distributed import launched_size

    run = prepare(args)
    if args.dry_run and launched_size() > 1:
        raise UsageError(f"{args.scene}: --dry-run estimates on one process: give it without mpiexec")
    if args.dry_run:
        return dry_run(args, run.total, max((x.dim for x in run.scenes), default=2))
    with StopRequest() as stop:
        summary = execute(run, args, stop)
    return print_result(args, summary, describe_run)
