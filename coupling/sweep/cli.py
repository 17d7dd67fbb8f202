"""The `kolk sweep` subcommand."""
from __future__ import annotations

import shlex
import signal
import sys
from pathlib import Path

from sph_core.schema import UsageError


def register(sub) -> None:
    sw = sub.add_parser("sweep", help="run a scene's variants in parallel on Dask (a local cluster, or --scheduler)",
                        description="Each variant is `kolk run SCENE --set KEY=VALUE ...` in DIR/<variant>/; "
                        "DIR/sweep.json lists values, commands and status; run again, a sweep skips finished "
                        "variants and resumes interrupted ones; `kolk report DIR` compares them.")
    sw.add_argument("scene", type=Path, help="a scene (TOML), or a sweep file with a [sweep] table")
    sw.add_argument("--set", action="append", default=[], metavar="KEY=V1,V2,...",
                    help="a dotted key and its values (repeatable): e.g. components.ship.thruster_power=1e6,2.5e6,4e6, "
                    "fluid:scene.dx=0.8,0.4 (COMPONENT:PATH: into a coupled scene's SPH scene)")
    sw.add_argument("--zip", action="store_true", help="pair the keys' values (all as many) instead of every combination")
    sw.add_argument("--ensemble", type=int, default=None, metavar="N", help="run each variant N times, members 1..N-1 "
                    "from start positions perturbed by 1e-6 dx (seeded); the report gives mean and spread")
    sw.add_argument("--until", type=float, help="end time [s] of every variant")
    sw.add_argument("--out", type=Path, help="the sweep's folder (default runs/sweep-<scene name>)")
    sw.add_argument("--workers", type=int, help="variants at once (default: as many as cores and variants allow)")
    sw.add_argument("--threads-per-worker", type=int, help="numba threads of each variant (default: cores / workers); "
                    "workers x threads may not exceed the machine's cores")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (e.g. tcp://host:8786, or of a "
                    "dask-jobqueue cluster) instead of a local cluster; its workers must see the scene and --out")
    sw.add_argument("--overwrite", action="store_true", help="run every variant again from its start")
    sw.add_argument("--force", action="store_true", help="run variants whose estimate exceeds the machine's memory "
                    "or 10 million steps (kolk run --force)")
    sw.add_argument("--check", action="store_true", help="check every variant and list them; run nothing")
    sw.add_argument("--json", action="store_true")
    sw.add_argument("--quiet", action="store_true", help="no progress lines")
    sw.set_defaults(handler=cmd_sweep, resume=False)


def _plan(args):
    from coupling.sweep.plan import is_sweep_file, plan_from_file, plan_from_options

    if args.ensemble is not None and args.ensemble < 1:
        raise UsageError(f"--ensemble = {args.ensemble}: must be >= 1")
    if is_sweep_file(args.scene):
        if args.set or args.zip or args.ensemble is not None:
            raise UsageError(f"{args.scene}: a sweep file names its own keys, zip and ensemble; --set, --zip and "
                             "--ensemble are for a scene")
        return plan_from_file(args.scene)
    return plan_from_options(args.scene, args.set, args.zip, args.ensemble or 1)


def cmd_sweep(args) -> int:
    from coupling.cli import print_result
    from coupling.sweep.runner import check, run_sweep

    try:
        import distributed  # noqa: F401
    except ImportError:
        raise UsageError("kolk sweep needs Dask distributed: pip install 'kolk[sweep]'") from None
    plan = _plan(args)
    out = args.out or Path("runs") / f"sweep-{plan.scene.stem}"
    options = (["--until", repr(args.until)] if args.until is not None else []) + (["--force"] if args.force else [])
    jobs = check(plan, out, options, args.overwrite)
    if args.check:
        return print_result(args, {"variants": [{"name": j.variant.name, "action": j.action, "command": j.command,
                                                 **j.estimate} for j in jobs]},
                            lambda r: "\n".join(f"{v['name']}: {v['action']}, {v['particles']:,} particles, "
                                                f"{v['steps']:,} steps: {shlex.join(v['command'])}" for v in r["variants"]))
    summary = run_sweep(plan, out, jobs, workers=args.workers, threads=args.threads_per_worker,
                        scheduler=args.scheduler, quiet=args.quiet)
    failed = [v for v in summary["variants"] if v["status"].startswith("failed")]
    signum = summary.get("interrupted")
    if signum:
        print(f"kolk: sweep interrupted by {signal.Signals(signum).name}; go on with the same command: "
              f"{shlex.join(['kolk', *sys.argv[1:]])}", file=sys.stderr)
    print_result(args, summary, lambda r: "\n".join(
        [f"{v['name']}: {v['status']}" + (f" ({v['wall_s']:.1f} s)" if v.get("wall_s") else "") for v in r["variants"]]
        + [f"sweep of {len(r['variants'])} variants in {r['wall_s']:.1f} s; {len(failed)} failed; "
           f"`kolk report {out}` compares them"]))
    return 128 + signum if signum else (1 if failed else 0)
