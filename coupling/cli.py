"""The `kolk` command: run, validate, study, bench, report, fmu."""
from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from sph_core.interrupt import Interrupted, StopRequest
from sph_core.schema import SceneError

STUDIES = ("stability", "accuracy")
VALIDATION_CASES = ("hydrostatic", "dambreak", "couette", "granular_collapse", "sand-column", "louvain",
                    "wave-tank")


def _emit_json(obj) -> None:
    print(json.dumps(obj, default=float))


def _print_result(args, result: dict, describe) -> int:
    """The command's figures: one JSON line with --json, else describe(result)."""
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


def _is_coupled(path: Path) -> bool:
    from sph_core.schema import read_toml

    return "coupling" in read_toml(path)


def _spacing(text: str):
    """--dx: a number, or NAME=NUMBER for one SPH component of a coupled scene."""
    name, _, value = text.rpartition("=")
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--dx = {text!r}: expected a spacing [m], or NAME=SPACING") from None
    return (name, number) if name else number


def _wall_seconds(text: str) -> float:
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


def _set_threads(args) -> None:
    if args.threads is None:
        return
    import numba

    if not 1 <= args.threads <= numba.config.NUMBA_NUM_THREADS:
        raise SceneError(f"--threads = {args.threads}: must be between 1 and {numba.config.NUMBA_NUM_THREADS} "
                         "(the cores numba sees)")
    numba.set_num_threads(args.threads)


def cmd_run_coupled(args) -> int:
    from coupling.cosim import cosim_from_dict, run_cosim, with_run_options
    from sph_core.schema import read_toml

    data = with_run_options(read_toml(args.scene), str(args.scene), until=args.until, dx=args.dx, vtk=args.vtk)
    cosim = cosim_from_dict(data, str(args.scene), args.scene.parent)
    out = args.out or Path("runs") / args.scene.stem
    with StopRequest() as stop:
        run_cosim(cosim, out=out, progress=not args.quiet, max_steps=args.steps, resume=args.resume,
                  checkpoint_every=args.checkpoint_every, stop=stop)
    summary = json.loads((Path(out) / "run.json").read_text())  # written by run_cosim
    return _print_result(args, summary, lambda r: (
        f"coupled run of {', '.join(r['components'])}: {r['macro_steps']} macro steps "
        f"to t = {r['sim_time']:.4g} s in {r['wall_s']:.1f} s; {r['status']}; output in {out}"))


def cmd_run(args) -> int:
    from sph_core.run import run_scene
    from sph_core.scene import load_scene

    if args.steps is not None and args.steps < 1:
        raise SceneError(f"{args.scene}: --steps = {args.steps}: must be >= 1")
    _set_threads(args)
    if _is_coupled(args.scene):
        return cmd_run_coupled(args)
    if isinstance(args.dx, tuple):
        raise SceneError(f"{args.scene}: --dx = {args.dx[0]}={args.dx[1]:g}: a plain scene has one spacing; give a number")
    scene = load_scene(args.scene).with_overrides(dx=args.dx, end_time=args.until, vtk=args.vtk or None)
    out = args.out or Path("runs") / scene.name
    with StopRequest() as stop:
        summary = run_scene(scene, out, max_steps=args.steps, progress=not args.quiet, resume=args.resume,
                            checkpoint_every=args.checkpoint_every, stop=stop)
    return _print_result(args, summary, lambda r: (
        f"{r['particles']} particles, {r['steps']} steps to t = {r['sim_time']:.4g} s in {r['wall_s']:.1f} s "
        f"({r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s); {r['status']}; output in {out}"))


def cmd_validate(args) -> int:
    import importlib

    module = args.case.replace("-", "_")
    case = importlib.import_module(f"coupling.validation.{module}")
    extra = {}
    if args.wave:
        if args.case != "wave-tank":
            raise SceneError(f"validate {args.case}: --wave = {args.wave!r}: only wave-tank has waves")
        extra["waves"] = [args.wave]
    result = case.run(dx=args.dx, out=args.out or Path("runs") / "validate" / module,
                      progress=not args.quiet, **extra)
    return _print_result(args, result, case.describe)


def cmd_study(args) -> int:
    import importlib

    case = importlib.import_module(f"coupling.validation.{args.study}")
    extra = {}
    if args.cases:
        if args.study != "accuracy":
            raise SceneError(f"study {args.study}: --cases = {args.cases!r}: only the accuracy study has cases")
        extra["cases"] = [c.strip() for c in args.cases.split(",") if c.strip()]
        unknown = sorted(set(extra["cases"]) - set(case.CASES))
        if unknown:
            raise SceneError(f"study accuracy: --cases = {args.cases!r}: no case {', '.join(unknown)} "
                             f"(cases: {', '.join(case.CASES)})")
    result = case.run(out=args.out or Path("runs") / "study" / args.study, quick=args.quick, **extra)
    return _print_result(args, result, case.describe)


def cmd_effects(args) -> int:
    from sph_core.effects import describe_table, markdown, table

    return _print_result(args, table(), lambda r: markdown() if args.markdown else describe_table())


def cmd_bench(args) -> int:
    from sph_core import bench as b

    try:
        if args.suite:
            from sph_core.bench_suite import describe_suite, suite

            return _print_result(args, suite(quick=args.quick), describe_suite)
        if args.profile:
            from sph_core.profile import describe_profile, profile_steps

            solver = b.warmed_solver(args.case, args.particles, args.off, args.threads, skin=args.skin)
            return _print_result(args, profile_steps(solver, args.steps or 100), describe_profile)
        if args.shares:
            result = b.shares(particles=args.particles, threads=args.threads, case=args.case,
                              steps=args.steps or 200, skin=args.skin)
        else:
            result = b.bench(particles=args.particles, off=args.off, threads=args.threads,
                             sim_time=args.sim_time, case=args.case, steps=args.steps, skin=args.skin)
    except ValueError as e:
        print(f"kolk bench: error: {e}", file=sys.stderr)
        return 2
    return _print_result(args, result, b.describe)


def cmd_report(args) -> int:
    from coupling.report import describe, report

    result = report(args.run, times=args.times, vtk=args.vtk)
    return _print_result(args, result, describe)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="kolk", description="Seabed scour by coupled SPH, ship and wave models.")
    sub = ap.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a scene (TOML)")
    r.add_argument("scene", type=Path)
    r.add_argument("--dx", type=_spacing, help="particle spacing [m], overrides the scene (a coupled scene: its SPH "
                   "component's; NAME=SPACING where it has several)")
    r.add_argument("--until", type=float, help="end time [s], overrides the scene")
    r.add_argument("--steps", type=int, help="stop after this many steps (a coupled scene: macro steps), "
                   "with a checkpoint to --resume from")
    r.add_argument("--threads", type=int, help="numba threads (default: all cores)")
    r.add_argument("--checkpoint-every", type=_wall_seconds, metavar="WALL_TIME",
                   help="also write a checkpoint at this wall-time interval, e.g. 300, 5min, 1h (default: the "
                   "scene's checkpoint_every, else 10min; checkpoints are written at every snapshot too)")
    r.add_argument("--out", type=Path, help="output folder (default runs/<scene name>)")
    r.add_argument("--json", action="store_true", help="print the summary as JSON on the last line")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--vtk", action="store_true", help="also write snapshots as ParaView files")
    r.add_argument("--resume", action="store_true", help="go on from the checkpoint that a run of the same scene "
                   "left in --out (--until may extend it)")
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
    st.add_argument("--cases", help="accuracy: only these cases, comma-separated (hydrostatic, dambreak, "
                    "couette, waves, ship, coupling)")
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

    from ship_dynamics.cli import register

    register(sub)
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.handler(args)
    except SceneError as e:
        print(f"kolk: error: {e}", file=sys.stderr)
        return 2
    except Interrupted as e:
        words = ["kolk", *(sys.argv[1:] if argv is None else argv)]
        words += [] if args.resume else ["--resume"]
        words += [] if args.out else ["--out", str(e.out)]
        print(f"kolk: {e}; checkpoint written; go on with: {shlex.join(words)}", file=sys.stderr)
        if args.json:
            _emit_json(json.loads((Path(e.out) / "run.json").read_text()))
        return e.exit_code
    except KeyboardInterrupt:
        print("kolk: stopped at once (a second interrupt); --resume goes on from the latest checkpoint",
              file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
