"""The `kolk` command: run, validate, study, bench, report, fmu."""
from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import warnings
from pathlib import Path

from coupling.cli_run import assignment, cmd_run, spacing, wall_seconds
from sph_core.interrupt import Interrupted
from sph_core.schema import SceneError, UsageError

STUDIES = ("stability", "accuracy")
VALIDATION_CASES = ("hydrostatic", "dambreak", "couette", "granular_collapse", "sand-column", "louvain",
                    "wave-tank")


def _emit_json(obj) -> None:
    print(json.dumps(obj, default=float))


def print_result(args, result: dict, describe) -> int:
    """The command's figures: one JSON line with --json, else describe(result) (on several MPI
    ranks: from rank 0)."""
    from sph_core.distributed import launched_rank

    if launched_rank() != 0:
        return 0
    if args.json:
        _emit_json(result)
    else:
        print(describe(result))
    return 0


def _times(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--times = {text!r}: expected numbers separated by commas") from None


def cmd_validate(args) -> int:
    import importlib

    module = args.case.replace("-", "_")
    case = importlib.import_module(f"coupling.validation.{module}")
    extra = {}
    if args.wave:
        if args.case != "wave-tank":
            raise UsageError(f"validate {args.case}: --wave = {args.wave!r}: only wave-tank has waves")
        extra["waves"] = [args.wave]
    result = case.run(dx=args.dx, out=args.out or Path("runs") / "validate" / module,
                      progress=not args.quiet, **extra)
    return print_result(args, result, case.describe)


def cmd_study(args) -> int:
    import importlib

    case = importlib.import_module(f"coupling.validation.{args.study}")
    extra = {}
    if args.cases:
        if args.study != "accuracy":
            raise UsageError(f"study {args.study}: --cases = {args.cases!r}: only the accuracy study has cases")
        extra["cases"] = [c.strip() for c in args.cases.split(",") if c.strip()]
        unknown = sorted(set(extra["cases"]) - set(case.CASES))
        if unknown:
            raise UsageError(f"study accuracy: --cases = {args.cases!r}: no case {', '.join(unknown)} "
                             f"(cases: {', '.join(case.CASES)})")
    result = case.run(out=args.out or Path("runs") / "study" / args.study, quick=args.quick, **extra)
    return print_result(args, result, case.describe)


def cmd_effects(args) -> int:
    from sph_core.effects import describe_table, markdown, table

    return print_result(args, table(), lambda r: markdown() if args.markdown else describe_table())


def cmd_bench(args) -> int:
    from sph_core import bench as b

    from sph_core.distributed import launched_size

    if launched_size() > 1 and (args.suite or args.profile or args.shares or args.contended):
        raise UsageError("bench --suite, --profile, --shares and --contended run on one process; "
                         "under mpiexec a plain `kolk bench` times the case over the ranks")
    try:
        if args.suite:
            if args.contended:
                raise UsageError("bench --suite --contended: the suite has its contended rows already")
            from sph_core.bench_suite import describe_suite, suite

            return print_result(args, suite(quick=args.quick), describe_suite)
        if args.profile:
            from contextlib import nullcontext

            from sph_core.profile import describe_profile, profile_steps

            solver = b.warmed_solver(args.case, args.particles, args.off, args.threads, skin=args.skin)
            with b.competing_load() if args.contended else nullcontext():
                result = profile_steps(solver, args.steps or 100)
            return print_result(args, dict(result, contended=args.contended), describe_profile)
        if args.shares:
            result = b.shares(particles=args.particles, threads=args.threads, case=args.case,
                              steps=args.steps or 200, skin=args.skin, contended=args.contended)
        else:
            result = b.bench(particles=args.particles, off=args.off, threads=args.threads,
                             sim_time=args.sim_time, case=args.case, steps=args.steps, skin=args.skin,
                             contended=args.contended)
    except ValueError as e:
        print(f"kolk bench: error: {e}", file=sys.stderr)
        return 2
    return print_result(args, result, b.describe)


def cmd_report(args) -> int:
    from coupling.report import describe, report

    result = report(args.run, times=args.times, vtk=args.vtk)
    return print_result(args, result, describe)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="kolk", description="Seabed scour by coupled SPH, ship and wave models.",
                                 epilog="--debug, anywhere on the line: show the traceback of an error")
    sub = ap.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scene (TOML)")
    r.add_argument("scene", type=Path)
    r.add_argument("--dx", type=spacing, help="particle spacing [m], overrides the scene (a coupled scene: its SPH "
                   "component's; NAME=SPACING where it has several)")
    r.add_argument("--until", type=float, help="end time [s], overrides the scene")
    r.add_argument("--set", type=assignment, action="append", metavar="KEY=VALUE",
                   help="replace one value of the scene (repeatable): a dotted path, e.g. effects.soil.max_viscosity=1e4, "
                   "blocks.bed.max.1=-1.0, components.ship.thruster_power=4e6, or COMPONENT:PATH into a coupled "
                   "scene's SPH scene, e.g. fluid:scene.dx=0.4")
    r.add_argument("--steps", type=int, help="stop after this many steps (a coupled scene: macro steps), "
                   "with a checkpoint to --resume from")
    r.add_argument("--threads", type=int, help="numba threads (default: all cores)")
    r.add_argument("--checkpoint-every", type=wall_seconds, metavar="WALL_TIME",
                   help="also write a checkpoint at this wall-time interval, e.g. 300, 5min, 1h (default: the "
                   "scene's checkpoint_every, else 10min; checkpoints are written at every snapshot too)")
    r.add_argument("--out", type=Path, help="output folder (default runs/<scene name>)")
    r.add_argument("--json", action="store_true", help="print the summary as JSON on the last line")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--vtk", action="store_true", help="also write snapshots as ParaView files")
    r.add_argument("--resume", action="store_true", help="go on from the checkpoint that a run of the same scene "
                   "left in --out (--until may extend it)")
    r.add_argument("--overwrite", action="store_true", help="replace the run that --out holds (by default an --out "
                   "holding a run is refused unless --resume)")
    r.add_argument("--dry-run", action="store_true", help="print the pre-flight estimate (particles, memory, steps, "
                   "a wall-time guess from this machine's speed) and stop")
    r.add_argument("--force", action="store_true", help="run even where the estimate exceeds the machine's memory "
                   "or the limit of 10 million steps")
    r.set_defaults(handler=cmd_run)

    v = sub.add_parser("validate", help="run a validation case against its reference")
    v.add_argument("case", choices=VALIDATION_CASES)
    v.add_argument("--dx", type=float, help="particle spacing [m] (default: the case's own)")
    v.add_argument("--out", type=Path, help="output folder (default runs/validate/<case>)")
    v.add_argument("--wave", help="wave-tank: only this wave (long or short); the report covers every run in --out")
    v.add_argument("--json", action="store_true")
    v.add_argument("--quiet", action="store_true")
    v.set_defaults(handler=cmd_validate)

    st = sub.add_parser("study", help="studies across cases: accuracy (error against wall time across resolutions and "
                        "coupling steps), stability (each hard case with and "
                        "without its safeguard)")
    st.add_argument("study", choices=STUDIES)
    st.add_argument("--quick", action="store_true", help="coarser points and fewer steps: a first look "
                    "(stability: 10 s, accuracy: about 5 minutes here)")
    st.add_argument("--out", type=Path, help="output folder (default runs/study/<study>)")
    st.add_argument("--cases", help="accuracy: only these cases, comma-separated (default: hydrostatic, dambreak, "
                    "couette, waves, ship, coupling; also the soil cases granular-collapse, sand-column, unberthing: "
                    "each soil law at three spacings; the full sand column takes hours)")
    st.add_argument("--json", action="store_true")
    st.set_defaults(handler=cmd_study)

    b = sub.add_parser("bench", help="particle-steps per second of a dam break (2D or 3D) or erosional dam break, "
                       "a profile of a step, or the whole benchmark suite")
    b.add_argument("--case", choices=("dambreak", "dambreak3d", "louvain", "wavetank"), default="dambreak",
                   help="dambreak, dambreak3d: water (gravity, viscosity, xsph); louvain: water on a soil bed, "
                        "adding turbulence, soil, suspension; wavetank: the wave tank at rest with its scene's "
                        "effects (adding density_diffusion, gradient_correction, damping)")
    b.add_argument("--particles", type=int, default=20000, help="approximate particle count")
    b.add_argument("--off", default="", help="comma-separated effects to switch off, e.g. xsph,suspension")
    b.add_argument("--shares", action="store_true", help="time the case with each effect off in turn: "
                   "the share of the step each effect costs (medians of 3 runs)")
    b.add_argument("--profile", action="store_true", help="where a step's time goes, pass by pass, against a "
                   "bare neighbour pass (default 100 steps)")
    b.add_argument("--suite", action="store_true", help="the benchmark suite: 2D dam break on 2 and 1 threads, "
                   "3D dam break, Louvain, size sweeps to 1M particles in 2D and 3D, start-up (4.5 min here)")
    b.add_argument("--quick", action="store_true", help="with --suite: one run a row, sweeps to 100k")
    b.add_argument("--contended", action="store_true", help="time the steps beside one busy single-threaded "
                   "process that the bench starts and stops (a shared machine)")
    b.add_argument("--threads", type=int, help="numba threads (default: all cores)")
    b.add_argument("--skin", type=float, default=0.0, help="neighbour-list skin, a share of h ([scene] skin; "
                   "default 0: lists built every step)")
    b.add_argument("--sim-time", type=float, help="simulated time stepped after warm-up [s] "
                   "(default 0.02 s for dambreak)")
    b.add_argument("--steps", type=int, help="steps after warm-up instead (default 200 for louvain, wavetank "
                   "and --shares, 50 for dambreak3d)")
    b.add_argument("--json", action="store_true")
    b.set_defaults(handler=cmd_bench)

    ef = sub.add_parser("effects", help="the effects a scene can name ([effects.NAME]), their parameters and "
                        "defaults, what each needs")
    ef.add_argument("--markdown", action="store_true", help="as the table of docs/scenes.md")
    ef.add_argument("--json", action="store_true")
    ef.set_defaults(handler=cmd_effects)

    rp = sub.add_parser("report", help="plots, bed profiles and maps, renders and a markdown summary of a run")
    rp.add_argument("run", type=Path, help="output folder of `kolk run` (holds timeseries.h5)")
    rp.add_argument("--times", type=_times, help="bed profiles at the snapshots nearest these times [s], "
                    "comma-separated (default: every snapshot)")
    rp.add_argument("--vtk", action="store_true", help="also write the snapshots as ParaView files "
                    "(vtk/*.vtp and particles.pvd)")
    rp.add_argument("--json", action="store_true")
    rp.set_defaults(handler=cmd_report)

    from coupling.sweep.cli import register as register_sweep
    from ship_dynamics.cli import register

    register_sweep(sub)
    register(sub)
    return ap


def _known(error: BaseException) -> bool:
    """An error of kolk's own (or of the machine: a file, memory), told in one line; anything else
    is a bug. The classes are looked up only in modules already imported."""
    classes = [("coupling.component", "ComponentError"), ("sph_core.solver", "SimulationError"),
               ("ship_dynamics.errors", "FmuError")]
    known = [getattr(sys.modules[m], c) for m, c in classes if m in sys.modules]
    return isinstance(error, (OSError, MemoryError, *known))


def _report_bug(args, error: BaseException) -> str:
    """Where the traceback of an unexpected error went: the run's log, else a file of its own."""
    import tempfile
    import traceback

    text = "".join(traceback.format_exception(error))
    log = Path(args.out or "") / "run.log" if getattr(args, "out", None) else None
    path = log if log is not None and log.is_file() else Path(tempfile.gettempdir()) / f"kolk-traceback-{os.getpid()}.txt"
    with open(path, "a", encoding="utf-8") as f:
        f.write(f"internal error:\n{text}")
    return str(path)


def main(argv=None) -> int:
    """kolk's entry point: one line for every error (exit 1; 2 for an option that cannot apply),
    the traceback only with --debug or, for a bug, in a file named in that line."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    if not debug:  # a warning is one line too
        warnings.formatwarning = lambda message, *_args, **_kw: f"kolk: warning: {' '.join(str(message).split())}\n"
    argv = [a for a in argv if a != "--debug"]
    args = parser().parse_args(argv)
    from sph_core.distributed import launched_rank, launched_size

    rank = launched_rank()
    say = (lambda line: print(line, file=sys.stderr)) if rank == 0 else (lambda line: None)
    try:
        if launched_size() > 1 and args.handler not in (cmd_run, cmd_bench):
            raise UsageError(f"kolk {argv[0] if argv else ''}: runs on one process; only `kolk run` and `kolk bench` "
                             f"share a scene over the {launched_size()} MPI ranks they were started on")
        return args.handler(args)
    except Interrupted as e:
        words = ["kolk", *(a for a in argv if a != "--overwrite")]
        words += [] if args.resume else ["--resume"]
        words += [] if args.out else ["--out", str(e.out)]
        if e.checkpoint:
            say(f"kolk: {e}; checkpoint written; go on with: {shlex.join(words)}")
        else:
            say(f"kolk: {e}; no checkpoint (a component cannot write one): the run cannot go on")
        if args.json and rank == 0:
            _emit_json(json.loads((Path(e.out) / "run.json").read_text()))
        return e.exit_code
    except KeyboardInterrupt:
        from sph_core import interrupt

        say("kolk: stopped at once (a second interrupt); --resume goes on from the latest checkpoint"
            if interrupt.FIRED is not None else "kolk: interrupted")
        return 130
    except Exception as e:
        if debug:
            raise
        from sph_core.distributed.ranks import collective_error

        line, code = error_line(args, e)
        if launched_size() > 1 and not collective_error(e):  # this rank alone: say so and end the others
            print(f"kolk: rank {rank}: {line}", file=sys.stderr, flush=True)
            from sph_core.distributed import abort

            abort(code)
        say(f"kolk: {line}")
        return code


def error_line(args, error: Exception) -> tuple[str, int]:
    """(one line saying what went wrong, the exit code): 2 for an option that cannot apply, 1
    for any other error; a bug's traceback goes to a file that the line names."""
    if isinstance(error, SceneError) or _known(error):
        return f"error: {' '.join(str(error).split())}", 2 if isinstance(error, UsageError) else 1
    return (f"internal error, a bug in kolk: {type(error).__name__}: {' '.join(str(error).split())[:300]}; please "
            f"report it on the kolk issue tracker with the traceback, written to {_report_bug(args, error)}"), 1


if __name__ == "__main__":
    sys.exit(main())
